// SIGTERM and SIGUSR1 (what Slurm sends before a time limit or preemption) request a checkpoint
// at the end of the current step and a clean exit with exit_interrupted.
#pragma once

#include "common/petsc_compat.hpp"

namespace mss {

/// Installs the handlers (after PetscInitialize, replacing PETSc's for these two signals).
void InstallStopSignalHandlers();
/// Whether a stop was requested on any rank. Collective.
PetscErrorCode StopRequested(MPI_Comm comm, bool *requested);

} // namespace mss
