// Shared by the explicit formulations on U = [x; v]: after each step the constrained coordinates
// follow the prescribed motion exactly, also across the kink at the end of a ramp, which
// integrating the ramp rate alone misses by O(dt). (Not for the first-order implicit methods:
// changing their solution between steps broke BDF's bitwise restart; their constrained rows
// integrate the ramp rate, O(dt) at a kink.)
#pragma once

#include "simulation/mechanical_system.hpp"

#include <petscts.h>

namespace mss {

inline PetscErrorCode SetPrescribedMotion(const MechanicalSystem &system, TS ts, double time) {
  PetscFunctionBeginUser;
  if (system.Conditions().GlobalConstrainedCount() == 0) PetscFunctionReturn(PETSC_SUCCESS);
  Vec state;
  PetscScalar *u;
  PetscCall(TSGetSolution(ts, &state));
  PetscCall(VecGetArray(state, &u));
  system.Conditions().SetPrescribedState(u, u + 3 * system.Lattice().OwnedCount(), time);
  PetscCall(VecRestoreArray(state, &u));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
