// The state TSALPHA2 carries between steps (the acceleration A, the previous step's X and V and
// start time, used by its error estimator), which PETSc keeps private. Saving and restoring it
// is what makes a generalized-alpha restart bitwise identical to an uninterrupted run; without
// it TSALPHA2 restarts with two backward-Euler half steps. Access goes through a mirror of the
// private struct, validated at run time against the public API; when it does not match, the
// functions say so and the caller falls back to PETSc's own restart.
#pragma once

#include "common/petsc_compat.hpp"

#include <petscts.h>

namespace mss {

/// Whether the mirror of TSALPHA2's private state matches this PETSc (call after TSSetUp).
PetscErrorCode Alpha2StateAccessible(TS ts, bool *accessible);
/// After a completed step: A_n, X_{n-1}, V_{n-1} and t_{n-1}.
PetscErrorCode GetAlpha2State(TS ts, Vec acceleration, Vec previous_positions, Vec previous_velocity,
                              PetscReal *previous_time);
/// Before the first step after a restart (from a pre-step hook): makes TSALPHA2 continue as if
/// it had taken the step that produced the current solution.
PetscErrorCode SetAlpha2State(TS ts, Vec acceleration, Vec previous_positions, Vec previous_velocity,
                              PetscReal previous_time);

} // namespace mss
