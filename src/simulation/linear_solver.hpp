// The default linear solver of the implicit methods and static solves, set before
// KSPSetFromOptions so that -ksp_type/-pc_type (or their prefixed forms) override it.
#pragma once

#include "common/petsc_compat.hpp"
#include "lattice/lattice.hpp"
#include "simulation/simulation.hpp"

#include <petscksp.h>

namespace mss {

/// Largest lattice (particles) solved directly by default: static solves, where the stiffness
/// alone is inverted and GAMG needs hundreds of iterations at nu -> 1/2, and implicit dynamics,
/// where the mass term helps GAMG (measured by runs/benchmarks/implicit_scaling.py: at 4,913
/// particles CG + GAMG took 0.75-3.4 s per generalized-alpha step against 3.5-7.1 s for MUMPS, at
/// 35,937 particles 10-19 s against 156-164 s, nu = 0.3 .. 0.49).
constexpr GlobalId direct_solver_particle_limit = 200000;
constexpr GlobalId direct_solver_particle_limit_dynamic = 20000;

/// Above this Poisson ratio the iterative default is the cell multigrid (solvers/cell_multigrid.hpp),
/// at and below it CG + GAMG: at nu <= 0.45 GAMG's iterations stay flat as the lattice is refined
/// and it is the cheaper of the two; towards nu = 1/2 they grow, the cell multigrid's do not
/// (docs/performance.md, runs/benchmarks/implicit_scaling.py).
constexpr double cell_multigrid_poisson_ratio = 0.45;
/// Largest coarse lattice (particles) the cell multigrid factors exactly; beyond, GAMG.
constexpr GlobalId cell_multigrid_coarse_limit = 50000;

/// The simulation's linear solver for matrices on its particles whose constrained rows and columns
/// are those of its boundary conditions (scene option -linear_solver, auto by default): up to
/// direct_limit particles the direct solver; larger, the cell multigrid when nu exceeds
/// cell_multigrid_poisson_ratio and its coarse lattice has at most cell_multigrid_coarse_limit
/// particles, else CG with smoothed-aggregation AMG (GAMG) using the rigid-body near-null space.
/// Records the choice in the summary.
PetscErrorCode SetDefaultLinearSolver(KSP ksp, Simulation &simulation,
                                      GlobalId direct_limit = direct_solver_particle_limit);

/// Chooses the Newton matrix of an implicit solve whose linear solver is ksp (options set): the
/// positive semidefinite part of the Hessian always for -jacobian positive, never for exact, and
/// for auto when ksp is iterative. At nu -> 1/2 the exact Hessian of a compressed state is
/// indefinite (the volume term's d2V and compressed springs), which breaks CG and AMG (measured:
/// 32^3 cells at nu = 0.4999, one generalized-alpha step, CG + GAMG diverged at every Newton
/// attempt); a direct solver keeps Newton's quadratic convergence. Sets it on the simulation's
/// model and records it in the summary.
PetscErrorCode ChooseNewtonMatrix(Simulation &simulation, KSP ksp);

} // namespace mss
