// The cell multigrid: a two-level preconditioner for the implicit Newton systems
//   J = A + k B^T B   (A: spring Hessian and mass term, B: per-cell volume gradients)
// whose iteration count stays nearly flat as the lattice is refined and as nu -> 1/2, where
// smoothed aggregation (GAMG) grows with both (docs/performance.md). PCMG with two levels:
//   - fine smoother: Chebyshev on additive Schwarz over (a) the free coordinates of each cell's 8
//     corners (CellPatchSmoother, exact patch inverses), ghost corners included, and (b) the free
//     coordinates of every lattice line of particles in x, y and z (LinePatchSmoother, banded
//     LDL^T; each line factored whole by the rank owning its middle particle), which carry the
//     volume-preserving modes alternating along a line that no cell patch can represent; the same
//     operator at every rank count; a patch of its own for every coordinate in no cell's patch
//     (constrained ones);
//   - interpolation: trilinear from the lattice with twice the spacing (the particles with even
//     lattice coordinates), renormalized where a coarse particle does not exist (masked lattices,
//     odd cell counts), zero towards constrained coarse coordinates; the rows of the cell centres
//     (three odd coordinates) are replaced by their J-harmonic extension at every rebuild, which
//     keeps the coarse level from locking smooth volume-preserving fields;
//   - coarse level: Galerkin (P^T J P), solved exactly (MUMPS LDL^T, redundantly on several ranks).
// It is a symmetric preconditioner (pre- and post-smoothing alike), for CG. Options:
// -cell_multigrid_lines false and -cell_multigrid_harmonic false switch (b) and the harmonic rows
// off (cell patches and a trilinear coarse level alone, for comparison).
#pragma once

#include "lattice/lattice.hpp"
#include "partition/distributed_lattice.hpp"

#include <petscksp.h>

#include <vector>

namespace mss {

/// The options of the cell multigrid (-cell_multigrid_reuse, _lines, _harmonic: true by default).
struct CellMultigridOptions {
  bool reuse = true, lines = true, harmonic = true;
};
/// Reads (and registers, for -help) the cell multigrid's options. Collective.
PetscErrorCode ReadCellMultigridOptions(MPI_Comm comm, CellMultigridOptions &options);

/// Number of coarse particles of the cell multigrid of lattice.
GlobalId CellMultigridCoarseCount(const Lattice &lattice);

/// The cell multigrid's interpolation P (fine coordinates x coarse coordinates, trilinear).
PetscErrorCode AssembleCellInterpolation(const Lattice &lattice, const DistributedLattice &distributed,
                                         const std::vector<PetscInt> &constrained_rows, Mat *interpolation);

/// Makes ksp CG preconditioned by the cell multigrid on the given lattice; constrained_rows are the
/// global rows of the constrained owned coordinates (increasing). Call before KSPSetFromOptions
/// (its options: -mg_levels_ksp_max_it, -mg_coarse_..., or -pc_type to replace it).
PetscErrorCode SetCellMultigrid(KSP ksp, const Lattice &lattice, const DistributedLattice &distributed,
                                const std::vector<PetscInt> &constrained_rows);

/// The patch inverses and the coarse factorization are built at the first set-up after this call
/// and kept for later Jacobians (Newton iterations of one nonlinear solve; the operator itself is
/// always the current one): the solvers call it before every time or load step. A no-op when ksp
/// does not use the cell multigrid. -cell_multigrid_reuse false rebuilds at every set-up.
PetscErrorCode RefreshCellMultigrid(KSP ksp);

} // namespace mss
