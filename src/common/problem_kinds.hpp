// What kind of problem a scene poses and which solver families it asks for: plain enums shared
// by the scene reader (io), the solvers and the simulation, with the option values that name them.
#pragma once

namespace mss {

enum class ProblemKind { dynamic, statics };
/// Newton matrix of the implicit solvers: the exact Hessian, its positive semidefinite part, or
/// auto (exact with a direct factorization, positive semidefinite with iterative solvers).
enum class JacobianKind { automatic, exact, positive };

/// Linear solver of the implicit solvers (before -ksp_type/-pc_type): auto (MUMPS LU on small
/// lattices, else the cell multigrid at high nu or GAMG), or one of them.
enum class LinearSolverKind { automatic, direct, gamg, cell_multigrid };

/// PetscOptionsEnum lists of the option values, in enum order (null-terminated as PETSc wants).
extern const char *const problem_kind_values[];
extern const char *const jacobian_kind_values[];
extern const char *const linear_solver_kind_values[];

} // namespace mss
