// The PETSc TS type "verlet": mss's velocity Verlet, the same drift-kick-drift scheme as
// TSBASICSYMPLECTIC's velverlet (half drift, kick with the force at the midpoint, half drift; one
// force evaluation per step, second order, symplectic), with the step done by one caller-supplied
// function that fuses the vector updates into two passes over the particles. The type does the
// TS bookkeeping (time, step events, fixed step size); the step function does the physics.
#pragma once

#include <petscts.h>

namespace mss {

inline constexpr const char *ts_type_verlet = "verlet";
/// The same TS type under the name of the implicit-volume formulation (its own step function).
inline constexpr const char *ts_type_implicit_volume = "implicit_volume";

/// Advances state (the TS solution) from time to time + step.
using VerletStepFunction = PetscErrorCode (*)(TS ts, PetscReal time, PetscReal step, Vec state,
                                              void *context);

/// Registers both names with TSRegister (once per process; later calls do nothing).
PetscErrorCode RegisterVerletTS();

/// The step function of a TS of type verlet (set before TSSolve).
PetscErrorCode VerletSetStepFunction(TS ts, VerletStepFunction step, void *context);

} // namespace mss
