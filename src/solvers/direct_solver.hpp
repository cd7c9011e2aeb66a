// Direct factorizations with MUMPS, reproducible at every rank count, and the test of whether a
// KSP solves directly.
#pragma once

#include "common/petsc_compat.hpp"

#include <petscksp.h>

namespace mss {

/// LU with MUMPS, on one rank directly and on several ranks redundantly (PCREDUNDANT: each rank
/// factors the whole matrix with sequential MUMPS), because MUMPS's parallel factorization is not
/// bitwise reproducible from run to run and exact restarts need reproducible solves. symmetric:
/// MUMPS's symmetric (LDL^T) factorization instead, half the work, for symmetric matrices.
/// package: the factorization package (MUMPS by default; CHOLMOD is the fastest for the small
/// cell-centred systems of the implicit volume term).
PetscErrorCode SetDirectSolver(KSP ksp, bool symmetric = false, MatSolverType package = MATSOLVERMUMPS);

/// KSPSetFromOptions, also on the KSP inside PCREDUNDANT, so that its options (prefix ..._redundant_)
/// are read now rather than at the first solve.
PetscErrorCode SetDirectSolverFromOptions(KSP ksp);

/// Whether ksp solves by a direct factorization (LU or Cholesky, also inside PCREDUNDANT), after
/// its options are set; lu (optional): whether by LU, which takes an unsymmetric matrix.
PetscErrorCode IsDirectSolver(KSP ksp, bool *direct, bool *lu = nullptr);

} // namespace mss
