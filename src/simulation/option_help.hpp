// mss run SCENE.yaml -help: every option mss reads, with its default. The scene's options are
// listed by the scene reader; this lists the solvers' (ts_, snes_, ksp_, pc_, schur_, stiffness_
// and the cell multigrid's) by setting up each solver object from the options database once,
// without a lattice or a run.
#pragma once

#include "common/petsc_compat.hpp"

namespace mss {

/// Collective.
PetscErrorCode PrintSolverOptionHelp(MPI_Comm comm);

} // namespace mss
