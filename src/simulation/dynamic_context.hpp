// Shared state of the dynamic solvers: the TS formulation chosen for the integrator, the work
// vectors, the mass and damping operators, and run monitoring. Internal to src/simulation.
#pragma once

#include "simulation/simulation.hpp"

#include <petscts.h>

#include <string>
#include <vector>

namespace mss {

/// How the equations M a = F(x, v, t) are handed to PETSc TS.
enum class Formulation {
  fused_verlet,          ///< verlet (verlet_ts.hpp): U = [x; v], one fused step function
  split_explicit,        ///< basicsymplectic: U = [x; v] with "position" and "momentum" splits
  first_order_explicit,  ///< rk, euler, ssp: U = [x; v], U' = [v; M^-1 (F - C v)]
  second_order_implicit, ///< alpha2: U = x, V = v, residual M a + C v - F
  first_order_implicit   ///< beuler, theta, cn, bdf, alpha...: U = [x; v] with an IFunction
};

struct DynamicContext {
  Simulation *simulation = nullptr;
  Formulation formulation = Formulation::split_explicit;
  PetscInt coordinates = 0; ///< 3 x owned particles
  Vec positions = nullptr;  ///< ghosted work copy of x
  Vec velocity = nullptr;   ///< work copy of v

  Vec cached_velocity = nullptr;     ///< split_explicit with damping: the latest v
  Mat reference_stiffness = nullptr; ///< K0 for Rayleigh stiffness damping (only when b > 0)
  Mat stiffness = nullptr;           ///< implicit: K(x) assembled
  double constraint_scale = 1;       ///< scale of the constraint rows (a typical stiffness)
  // monitoring
  double start_wall = 0, next_progress = 0, final_time = 0;
  double reference_energy = 0; ///< total energy at the first check after all ramps ended
  bool has_reference_energy = false;
  double loading_end = 0; ///< time when the last displacement ramp ends
  PetscInt check_interval = 20;
  // verlet: positions holds the midpoint x + dt/2 v of the step starting at midpoint_time
  bool midpoint_valid = false;
  double midpoint_time = 0, midpoint_step = 0;
  PetscInt step_cap = 0;   ///< fixed steps: the step count that ends the run at ts_max_time (0: none set)
  PetscInt step_limit = 0; ///< the user's ts_max_steps
  std::string failure;
  // checkpoints
  double next_checkpoint = 0;
  bool restore_state = false;     ///< restart: hand the integrator its saved state before the first step
  bool state_accessible = false;  ///< the integrator's private state can be read and written
  std::vector<Vec> state_vectors; ///< particle vectors of the integrator state (alpha2, bdf)
  std::vector<Vec> history;       ///< BDF: past solutions U = [x; v]
  bool interrupted = false;
};

/// U = [x; v] <-> (x, v), owned coordinates.
PetscErrorCode PackState(const DynamicContext &context, Vec positions, Vec velocity, Vec state);
PetscErrorCode UnpackState(const DynamicContext &context, Vec state, Vec positions, Vec velocity);
/// forces -= a M v + b K0 v (no-op without damping).
PetscErrorCode AddDampingForces(const DynamicContext &context, Vec velocity, Vec forces);
/// Sets the IFunction, IJacobian and the Schur-complement preconditioner of the first-order
/// implicit formulation on ts.
PetscErrorCode SetupFirstOrderImplicit(DynamicContext &context, TS ts, Vec state);
PetscErrorCode DestroyFirstOrderImplicit(DynamicContext &context);
/// The linear solver of the stiffness system inside the first-order implicit methods' Schur step.
PetscErrorCode FirstOrderImplicitLinearSolver(const DynamicContext &context, KSP *ksp);

} // namespace mss
