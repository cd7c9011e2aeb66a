// The default linear solver of the implicit methods and static solves, set before
// KSPSetFromOptions so that -ksp_type/-pc_type (or their prefixed forms) override it.
#pragma once

#include "common/petsc_compat.hpp"
#include "lattice/lattice.hpp"

#include <petscksp.h>

namespace mss {

/// Largest lattice (particles) solved directly by default.
constexpr GlobalId direct_solver_particle_limit = 200000;

/// Up to direct_solver_particle_limit particles: LU with MUMPS, on one rank directly and on
/// several ranks redundantly (PCREDUNDANT: each rank factors the whole matrix with sequential
/// MUMPS), because MUMPS's parallel factorization is not bitwise reproducible from run to run
/// and exact restarts need reproducible solves. Larger: CG with smoothed-aggregation AMG (GAMG)
/// using the rigid-body near-null space of the matrix.
PetscErrorCode SetDefaultLinearSolver(KSP ksp, GlobalId particles);

} // namespace mss
