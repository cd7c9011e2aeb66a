// The state that PETSc's multistep-like integrators carry between steps and keep private:
// TSALPHA2's acceleration A and previous step (X, V, start time, used by its error estimator),
// and TSBDF's step history (order, past times and solutions). Saving and restoring it is what
// makes a restart bitwise identical to an uninterrupted run; without it these methods restart
// (alpha2 with two backward-Euler half steps, BDF at order 1). Access goes through mirrors of the
// private structs of PETSc 3.18, validated at run time against the public API; when a mirror
// does not match, the functions say so and the caller falls back to PETSc's own restart.
#pragma once

#include "common/petsc_compat.hpp"

#include <petscts.h>

#include <vector>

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

/// Whether the mirror of TSBDF's private state matches this PETSc (call after TSSetUp).
PetscErrorCode BdfStateAccessible(TS ts, bool *accessible);
/// Number of past solutions TSBDF holds now.
PetscErrorCode GetBdfHistoryLength(TS ts, PetscInt *length);
/// After a completed step: scalars = {k, n, time[0..7]} and history[i] = the i+1-th past solution.
PetscErrorCode GetBdfState(TS ts, std::vector<double> &scalars, const std::vector<Vec> &history);
/// Before the first step after a restart (pre-step hook).
PetscErrorCode SetBdfState(TS ts, const std::vector<double> &scalars, const std::vector<Vec> &history);

} // namespace mss
