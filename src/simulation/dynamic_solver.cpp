// Dynamic problems with PETSc TS: explicit velocity Verlet (TSBASICSYMPLECTIC) and Runge-Kutta,
// implicit generalized-alpha (TSALPHA2), and the first-order implicit methods (beuler, theta/CN,
// bdf). Explicit runs estimate the stable step before starting and refuse a larger one unless
// forced. Every step is checked for blow-up (non-finite values) and, every few steps, for
// inverted cells; a run that fails stops with a message naming the step, the time and the cell.
#include "simulation/dynamic_context.hpp"

#include "common/signals.hpp"
#include "simulation/integrator_state.hpp"
#include "simulation/linear_solver.hpp"
#include "simulation/stable_time_step.hpp"
#include "simulation/verlet_ts.hpp"
#include "solvers/cell_multigrid.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace mss {

PetscErrorCode PackState(const DynamicContext &context, Vec positions, Vec velocity, Vec state) {
  const PetscScalar *x, *v;
  PetscScalar *u;
  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(positions, &x));
  PetscCall(VecGetArrayRead(velocity, &v));
  PetscCall(VecGetArray(state, &u));
  std::copy(x, x + context.coordinates, u);
  std::copy(v, v + context.coordinates, u + context.coordinates);
  PetscCall(VecRestoreArray(state, &u));
  PetscCall(VecRestoreArrayRead(velocity, &v));
  PetscCall(VecRestoreArrayRead(positions, &x));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode UnpackState(const DynamicContext &context, Vec state, Vec positions, Vec velocity) {
  const PetscScalar *u;
  PetscScalar *x, *v;
  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(state, &u));
  PetscCall(VecGetArray(positions, &x));
  PetscCall(VecGetArray(velocity, &v));
  std::copy(u, u + context.coordinates, x);
  std::copy(u + context.coordinates, u + 2 * context.coordinates, v);
  PetscCall(VecRestoreArray(velocity, &v));
  PetscCall(VecRestoreArray(positions, &x));
  PetscCall(VecRestoreArrayRead(state, &u));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode AddDampingForces(const DynamicContext &context, Vec velocity, Vec forces) {
  const Scene &scene = context.simulation->GetScene();
  PetscFunctionBeginUser;
  if (scene.damping_mass > 0) {
    Vec momentum;
    PetscCall(VecDuplicate(velocity, &momentum));
    PetscCall(VecPointwiseMult(momentum, context.simulation->Model().LumpedMass(), velocity));
    PetscCall(VecAXPY(forces, -scene.damping_mass, momentum));
    PetscCall(VecDestroy(&momentum));
  }
  if (context.reference_stiffness) {
    Vec product;
    PetscCall(VecDuplicate(velocity, &product));
    PetscCall(MatMult(context.reference_stiffness, velocity, product));
    PetscCall(VecAXPY(forces, -scene.damping_stiffness, product));
    PetscCall(VecDestroy(&product));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

namespace {

// dv/dt = M^-1 (F(x) - C v), zero on constrained coordinates.
PetscErrorCode Acceleration(DynamicContext &c, double time, Vec velocity, Vec acceleration) {
  Simulation &s = *c.simulation;
  PetscFunctionBeginUser;
  PetscCall(s.Model().ComputeForces(c.positions, s.Forces(), nullptr));
  PetscCall(AddDampingForces(c, velocity, s.Forces()));
  PetscCall(VecPointwiseDivide(acceleration, s.Forces(), s.Model().LumpedMass()));
  PetscCall(s.Conditions().SetConstrained(acceleration, 0.0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode FirstOrderRightHandSide(TS, PetscReal time, Vec state, Vec rate, void *context) {
  DynamicContext &c = *(DynamicContext *)context;
  PetscFunctionBeginUser;
  PetscCall(UnpackState(c, state, c.positions, c.velocity));
  Vec acceleration;
  PetscCall(VecDuplicate(c.velocity, &acceleration));
  PetscCall(Acceleration(c, time, c.velocity, acceleration));
  PetscCall(c.simulation->Conditions().SetVelocities(c.velocity, time)); // dx/dt of constrained = ramp rate
  PetscCall(PackState(c, c.velocity, acceleration, rate));
  PetscCall(VecDestroy(&acceleration));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Split form for TSBASICSYMPLECTIC: the position split gets v and returns dx/dt; the momentum
// split gets x and returns dv/dt. Damping uses the latest velocity the position split saw.
PetscErrorCode PositionRate(TS, PetscReal time, Vec velocity, Vec rate, void *context) {
  DynamicContext &c = *(DynamicContext *)context;
  PetscFunctionBeginUser;
  PetscCall(VecCopy(velocity, rate));
  if (c.cached_velocity) PetscCall(VecCopy(velocity, c.cached_velocity));
  PetscCall(c.simulation->Conditions().SetVelocities(rate, time));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode MomentumRate(TS, PetscReal time, Vec positions, Vec rate, void *context) {
  DynamicContext &c = *(DynamicContext *)context;
  PetscFunctionBeginUser;
  PetscCall(VecCopy(positions, c.positions));
  PetscCall(Acceleration(c, time, c.cached_velocity ? c.cached_velocity : c.velocity, rate));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// One step of the verlet TS type, drift-kick-drift:
//   x_h = x + dt/2 v (constrained coordinates: prescribed at t + dt/2),
//   v  += dt M^-1 (F(x_h) - C v),   x = x_h + dt/2 v,
// in one pass over the particles after the force evaluation, which also writes the next step's
// midpoint x + dt/2 v into the ghosted position vector (the same arithmetic as computing it at
// the start of the next step, so results do not depend on whether it was kept). CurrentState
// overwrites that vector, which makes the next step compute the midpoint afresh. Damping uses the
// velocity at the start of the step (as the basicsymplectic split does); the constrained
// coordinates of x and v are set to the prescribed motion by PostStep (the midpoint of constrained
// coordinates is the prescribed position, set afresh every step).
PetscErrorCode VerletStep(TS, PetscReal time, PetscReal step, Vec state, void *context) {
  DynamicContext &c = *(DynamicContext *)context;
  Simulation &s = *c.simulation;
  const PetscReal half = 0.5 * step;
  const PetscInt n = c.coordinates;
  const bool damped = s.GetScene().HasDamping();
  PetscScalar *u, *midpoint, *start_velocity = nullptr;
  PetscFunctionBeginUser;
  // With damping the start velocity is read afresh (PostStep changes the constrained velocities,
  // which stiffness damping couples to the free ones).
  if (damped || !(c.midpoint_valid && c.midpoint_time == time && c.midpoint_step == step)) {
    PetscCall(VecGetArray(state, &u));
    PetscCall(VecGetArray(c.positions, &midpoint));
    if (damped) PetscCall(VecGetArray(c.velocity, &start_velocity));
    for (PetscInt q = 0; q < n; ++q) {
      midpoint[q] = u[q] + half * u[n + q];
      if (damped) start_velocity[q] = u[n + q];
    }
    if (damped) PetscCall(VecRestoreArray(c.velocity, &start_velocity));
    PetscCall(VecRestoreArray(c.positions, &midpoint));
    PetscCall(VecRestoreArray(state, &u));
  }
  c.midpoint_valid = false;
  PetscCall(s.Conditions().SetPositions(c.positions, time + half, 0.0, false));
  PetscCall(s.Model().ComputeForces(c.positions, s.Forces(), nullptr));
  if (damped) PetscCall(AddDampingForces(c, c.velocity, s.Forces()));
  const PetscScalar *force, *mass;
  PetscCall(VecGetArray(state, &u));
  PetscCall(VecGetArrayRead(s.Forces(), &force));
  PetscCall(VecGetArrayRead(s.Model().LumpedMass(), &mass));
  PetscCall(VecGetArray(c.positions, &midpoint));
  PetscScalar *position = u, *velocity = u + n;
  for (PetscInt q = 0; q < n; ++q) {
    velocity[q] += step * force[q] / mass[q];
    position[q] = midpoint[q] + half * velocity[q];
    midpoint[q] = position[q] + half * velocity[q]; // the next step's midpoint
  }
  PetscCall(VecRestoreArray(c.positions, &midpoint));
  PetscCall(VecRestoreArrayRead(s.Model().LumpedMass(), &mass));
  PetscCall(VecRestoreArrayRead(s.Forces(), &force));
  PetscCall(VecRestoreArray(state, &u));
  c.midpoint_valid = true;
  c.midpoint_time = time + step; // the next step starts where TSStep_Verlet puts ts->ptime
  c.midpoint_step = step;
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Generalized-alpha residual M a + C v - F(x); constrained rows: scale (x - x_prescribed(t)). The
// forces are evaluated with the constrained positions at their prescribed values, so the free
// rows do not depend on the constrained unknowns: the Jacobian with those rows and columns
// zeroed is then exact (and symmetric, as CG needs), also while a plate moves and the Newton
// iterate still lags behind it.
PetscErrorCode SecondOrderResidual(TS, PetscReal time, Vec positions, Vec velocity, Vec acceleration,
                                   Vec residual, void *context) {
  DynamicContext &c = *(DynamicContext *)context;
  Simulation &s = *c.simulation;
  PetscFunctionBeginUser;
  PetscCall(VecCopy(positions, c.positions));
  PetscCall(s.Conditions().SetPositions(c.positions, time, 0.0, false));
  PetscCall(s.Model().ComputeForces(c.positions, s.Forces(), nullptr));
  PetscCall(AddDampingForces(c, velocity, s.Forces()));
  PetscCall(VecPointwiseMult(residual, s.Model().LumpedMass(), acceleration));
  PetscCall(VecAXPY(residual, -1.0, s.Forces()));
  PetscCall(s.Conditions().SetConstraintResidual(positions, time, 0.0, false, c.constraint_scale, residual));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SecondOrderJacobian(TS, PetscReal time, Vec positions, Vec, Vec, PetscReal shift_velocity,
                                   PetscReal shift_acceleration, Mat jacobian, Mat preconditioner,
                                   void *context) {
  DynamicContext &c = *(DynamicContext *)context;
  Simulation &s = *c.simulation;
  const Scene &scene = s.GetScene();
  PetscFunctionBeginUser;
  PetscCall(VecCopy(positions, c.positions));
  PetscCall(s.Conditions().SetPositions(c.positions, time, 0.0, false));
  PetscCall(s.Model().AssembleStiffness(c.positions, preconditioner));
  if (c.reference_stiffness)
    PetscCall(MatAXPY(preconditioner, shift_velocity * scene.damping_stiffness, c.reference_stiffness,
                      SAME_NONZERO_PATTERN));
  Vec diagonal;
  PetscCall(VecDuplicate(c.velocity, &diagonal));
  PetscCall(VecCopy(s.Model().LumpedMass(), diagonal));
  PetscCall(VecScale(diagonal, shift_acceleration + shift_velocity * scene.damping_mass));
  PetscCall(MatDiagonalSet(preconditioner, diagonal, ADD_VALUES));
  PetscCall(VecDestroy(&diagonal));
  const std::vector<PetscInt> &rows = s.Conditions().ConstrainedRows();
  PetscCall(MatZeroRowsColumns(preconditioner, (PetscInt)rows.size(), rows.data(), c.constraint_scale,
                               nullptr, nullptr));
  if (jacobian != preconditioner) {
    PetscCall(MatAssemblyBegin(jacobian, MAT_FINAL_ASSEMBLY));
    PetscCall(MatAssemblyEnd(jacobian, MAT_FINAL_ASSEMBLY));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Positions of the current TS state, into c.positions (ghosted) and c.velocity.
PetscErrorCode CurrentState(DynamicContext &c, TS ts) {
  Vec solution;
  PetscFunctionBeginUser;
  c.midpoint_valid = false; // c.positions held the verlet midpoint
  PetscCall(TSGetSolution(ts, &solution));
  if (c.formulation == Formulation::second_order_implicit) {
    Vec positions, velocity;
    PetscCall(TS2GetSolution(ts, &positions, &velocity));
    PetscCall(VecCopy(positions, c.positions));
    PetscCall(VecCopy(velocity, c.velocity));
  } else
    PetscCall(UnpackState(c, solution, c.positions, c.velocity));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Particle vectors for the integrator state, created on first use.
PetscErrorCode StateVectors(DynamicContext &c, size_t count) {
  PetscFunctionBeginUser;
  while (c.state_vectors.size() < count) {
    Vec v;
    PetscCall(VecDuplicate(c.velocity, &v));
    c.state_vectors.push_back(v);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

bool IsBdf(TS ts) {
  PetscBool is_bdf = PETSC_FALSE;
  PetscObjectTypeCompare((PetscObject)ts, TSBDF, &is_bdf);
  return is_bdf;
}

PetscErrorCode CheckStateAccess(DynamicContext &c, TS ts) {
  PetscFunctionBeginUser;
  if (c.formulation == Formulation::second_order_implicit)
    PetscCall(Alpha2StateAccessible(ts, &c.state_accessible));
  else if (IsBdf(ts))
    PetscCall(BdfStateAccessible(ts, &c.state_accessible));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Writes a checkpoint of the current TS state (positions, velocities and the integrator's own
// state where it carries one).
PetscErrorCode WriteDynamicCheckpoint(DynamicContext &c, TS ts, std::string &path) {
  Simulation &s = *c.simulation;
  PetscFunctionBeginUser;
  PetscInt step;
  PetscReal time, dt;
  PetscCall(TSGetStepNumber(ts, &step));
  PetscCall(TSGetTime(ts, &time));
  PetscCall(TSGetTimeStep(ts, &dt));
  PetscCall(CurrentState(c, ts));
  std::vector<std::pair<std::string, Vec>> vectors = {{"position", c.positions}, {"velocity", c.velocity}};
  PetscReal previous_time = time;
  std::vector<double> scalars;
  if (c.cached_velocity) vectors.push_back({"cached_velocity", c.cached_velocity});
  if (c.state_accessible && c.formulation == Formulation::second_order_implicit) {
    PetscCall(StateVectors(c, 3));
    PetscCall(GetAlpha2State(ts, c.state_vectors[0], c.state_vectors[1], c.state_vectors[2], &previous_time));
    vectors.push_back({"acceleration", c.state_vectors[0]});
    vectors.push_back({"previous_position", c.state_vectors[1]});
    vectors.push_back({"previous_velocity", c.state_vectors[2]});
  } else if (c.state_accessible && IsBdf(ts)) {
    PetscInt length;
    PetscCall(GetBdfHistoryLength(ts, &length));
    Vec solution;
    PetscCall(TSGetSolution(ts, &solution));
    while ((PetscInt)c.history.size() < length) {
      Vec v;
      PetscCall(VecDuplicate(solution, &v));
      c.history.push_back(v);
    }
    const std::vector<Vec> history(c.history.begin(), c.history.begin() + length);
    PetscCall(GetBdfState(ts, scalars, history));
    PetscCall(StateVectors(c, 2 * length));
    for (PetscInt i = 0; i < length; ++i) {
      PetscCall(UnpackState(c, history[i], c.state_vectors[2 * i], c.state_vectors[2 * i + 1]));
      vectors.push_back({"bdf_history_" + std::to_string(i) + "_position", c.state_vectors[2 * i]});
      vectors.push_back({"bdf_history_" + std::to_string(i) + "_velocity", c.state_vectors[2 * i + 1]});
    }
  }
  PetscCall(s.WriteCheckpoint(time, step, dt, previous_time, vectors, scalars, path));
  PetscFunctionReturn(PETSC_SUCCESS);
}

DynamicContext &ContextOf(TS ts) {
  void *context = nullptr;
  TSGetApplicationContext(ts, &context);
  return *(DynamicContext *)context;
}

// The KSP that solves the particle-sized systems of an implicit method (SNES's for alpha2, the
// velocity-eliminating preconditioner's for the first-order methods); null when explicit.
PetscErrorCode ImplicitLinearSolver(const DynamicContext &c, TS ts, KSP *ksp) {
  PetscFunctionBeginUser;
  *ksp = nullptr;
  if (c.formulation == Formulation::second_order_implicit) {
    SNES snes;
    PetscCall(TSGetSNES(ts, &snes));
    PetscCall(SNESGetKSP(snes, ksp));
  } else if (c.formulation == Formulation::first_order_implicit)
    PetscCall(FirstOrderImplicitLinearSolver(c, ksp));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Before every step: a fresh cell multigrid for the step's Newton iterations; after a restart,
// hand the integrator the state it had at the checkpoint.
PetscErrorCode PreStep(TS ts) {
  PetscFunctionBeginUser;
  DynamicContext &c = ContextOf(ts);
  KSP ksp;
  PetscCall(ImplicitLinearSolver(c, ts, &ksp));
  if (ksp) PetscCall(RefreshCellMultigrid(ksp)); // rebuilt once per time step
  if (!c.restore_state) PetscFunctionReturn(PETSC_SUCCESS);
  c.restore_state = false;
  PetscCall(CheckStateAccess(c, ts));
  const Simulation &s = *c.simulation;
  if (!c.state_accessible) {
    PetscCall(s.Print(
        "mss: warning: cannot restore the integrator's state in this PETSc: the restart starts it afresh "
        "(not bitwise identical)\n"));
  } else if (c.formulation == Formulation::second_order_implicit) {
    PetscCall(SetAlpha2State(ts, s.RestartVector("acceleration"), s.RestartVector("previous_position"),
                             s.RestartVector("previous_velocity"), s.RestartHeader().previous_time));
  } else {
    const std::vector<double> &scalars = s.RestartHeader().integrator_scalars;
    const PetscInt length = scalars.size() == 10 ? (PetscInt)scalars[1] : 0;
    Vec solution;
    PetscCall(TSGetSolution(ts, &solution));
    std::vector<Vec> history(length);
    for (PetscInt i = 0; i < length; ++i) {
      const std::string name = "bdf_history_" + std::to_string(i);
      Vec x = s.RestartVector(name + "_position"), v = s.RestartVector(name + "_velocity");
      PetscCheck(x && v, s.Comm(), PETSC_ERR_USER_INPUT, "the checkpoint lacks the BDF history vector %s",
                 name.c_str());
      PetscCall(VecDuplicate(solution, &history[i]));
      PetscCall(PackState(c, x, v, history[i]));
    }
    PetscCall(SetBdfState(ts, scalars, history));
    for (Vec &v : history)
      PetscCall(VecDestroy(&v));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

// After every step: blow-up and inverted-cell checks (a failure stops TSSolve), and progress.
PetscErrorCode PostStep(TS ts) {
  PetscFunctionBeginUser;
  DynamicContext &c = ContextOf(ts);
  Simulation &s = *c.simulation;
  PetscInt step;
  PetscReal time;
  Vec state;
  PetscCall(TSGetStepNumber(ts, &step));
  PetscCall(TSGetTime(ts, &time));
  PetscCall(TSGetSolution(ts, &state));
  if (!c.failure.empty()) PetscFunctionReturn(PETSC_SUCCESS);
  if ((c.formulation == Formulation::fused_verlet || c.formulation == Formulation::split_explicit ||
       c.formulation == Formulation::first_order_explicit) &&
      s.Conditions().GlobalConstrainedCount() > 0) {
    // Explicit methods: the constrained coordinates follow the prescribed motion exactly, also
    // across the kink at the end of a ramp, which integrating the ramp rate alone misses by O(dt).
    // (Not for the first-order implicit methods: changing their solution between steps broke
    // BDF's bitwise restart; their constrained rows integrate the ramp rate, O(dt) at a kink.)
    PetscScalar *u;
    PetscCall(VecGetArray(state, &u));
    s.Conditions().SetPrescribedState(u, u + c.coordinates, time);
    PetscCall(VecRestoreArray(state, &u));
  }
  // Blow-up checks every check_interval steps (a non-finite state stays non-finite).
  PetscReal norm = 0;
  const bool check = step % c.check_interval == 0 || time >= c.final_time;
  if (check) PetscCall(VecNorm(state, NORM_INFINITY, &norm));
  char message[512] = "";
  if (PetscIsInfOrNanReal(norm)) {
    // the first non-finite cell (volume statistics treat NaN as the minimum)
    PetscCall(CurrentState(c, ts));
    VolumeStatistics volume;
    PetscCall(s.Model().ComputeVolumeStatistics(c.positions, volume));
    const auto cell = s.Lattice().GetLattice().CellIndex(std::max<GlobalId>(volume.minimum_cell, 0));
    std::snprintf(
        message, sizeof(message),
        "blow-up: non-finite positions or velocities at step %d, t = %.6g, cell (%lld, %lld, %lld); reduce "
        "ts_dt (stable estimate %.4g) or use an implicit ts_type",
        (int)step, (double)time, (long long)cell[0], (long long)cell[1], (long long)cell[2],
        s.Summary().stable_dt);
  } else if (check) {
    PetscCall(CurrentState(c, ts));
    VolumeStatistics volume;
    PetscCall(s.Model().ComputeVolumeStatistics(c.positions, volume));
    if (!(volume.minimum_ratio > 0)) {
      const auto cell = s.Lattice().GetLattice().CellIndex(volume.minimum_cell);
      std::snprintf(
          message, sizeof(message),
          "inverted cell: V/V0 = %.4g at cell (%lld, %lld, %lld) (id %lld), step %d, t = %.6g; reduce "
          "ts_dt or use an implicit ts_type",
          volume.minimum_ratio, (long long)cell[0], (long long)cell[1], (long long)cell[2],
          (long long)volume.minimum_cell, (int)step, (double)time);
    } else if (time >= c.loading_end) {
      // A passive system does not gain energy once loading has ended: growth means instability.
      ModelEnergy energy;
      PetscCall(s.Model().ComputeEnergy(c.positions, energy));
      Vec momentum;
      PetscCall(VecDuplicate(c.velocity, &momentum));
      PetscCall(VecPointwiseMult(momentum, s.Model().LumpedMass(), c.velocity));
      PetscScalar twice_kinetic;
      PetscCall(VecDot(momentum, c.velocity, &twice_kinetic));
      PetscCall(VecDestroy(&momentum));
      const double total = energy.Potential() + 0.5 * twice_kinetic;
      const Scene &scene = s.GetScene();
      const double floor = 1e-9 * scene.material.young_modulus * s.Summary().volume_initial;
      if (!c.has_reference_energy)
        c.reference_energy = total, c.has_reference_energy = true;
      else if (total > c.reference_energy + 0.5 * std::abs(c.reference_energy) + floor) {
        const auto cell = s.Lattice().GetLattice().CellIndex(std::max<GlobalId>(volume.minimum_cell, 0));
        std::snprintf(
            message, sizeof(message),
            "energy growth: total energy %.6g J exceeds %.6g J (end of loading) at step %d, t = %.6g "
            "(most compressed cell (%lld, %lld, %lld), V/V0 = %.4g); reduce ts_dt (stable estimate %.4g) "
            "or use an implicit ts_type",
            total, c.reference_energy, (int)step, (double)time, (long long)cell[0], (long long)cell[1],
            (long long)cell[2], volume.minimum_ratio, s.Summary().stable_dt);
      }
    }
  }
  if (!message[0]) {
    bool stop;
    PetscCall(StopRequested(s.Comm(), &stop));
    const double interval = s.GetScene().checkpoint_interval;
    const bool due = interval > 0 && time >= c.next_checkpoint - 1e-9 * interval;
    if (!c.state_accessible) PetscCall(CheckStateAccess(c, ts));
    if (stop || due) {
      std::string path;
      PetscCall(WriteDynamicCheckpoint(c, ts, path));
      while (interval > 0 && c.next_checkpoint <= time + 1e-9 * interval)
        c.next_checkpoint += interval;
      if (stop) {
        std::snprintf(message, sizeof(message), "stopped by signal at step %d, t = %.6g; checkpoint %s",
                      (int)step, (double)time, path.c_str());
        c.interrupted = true;
      }
    }
  }
  if (message[0]) {
    c.failure = message;
    PetscCall(s.Print("mss: %s\n", message));
    PetscCall(TSSetConvergedReason(ts, TS_CONVERGED_USER));
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  if (s.FrameDue(time)) {
    PetscCall(CurrentState(c, ts));
    PetscCall(s.WriteFrame(time, c.positions, c.velocity));
  }
  const double now = MPI_Wtime();
  if (s.GetScene().progress_interval > 0 && now >= c.next_progress) {
    const double elapsed = now - c.start_wall, fraction = time / c.final_time;
    PetscCall(s.Print("mss: t = %.6g of %.6g s, step %d, %.1f steps/s, %.0f s left\n", (double)time,
                      c.final_time, (int)step, step / elapsed,
                      fraction > 0 ? elapsed * (1 - fraction) / fraction : 0.0));
    c.next_progress = now + s.GetScene().progress_interval;
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

Formulation FormulationOf(const std::string &type) {
  if (type == ts_type_verlet) return Formulation::fused_verlet;
  if (type == TSBASICSYMPLECTIC) return Formulation::split_explicit;
  if (type == TSRK || type == TSEULER || type == TSSSP) return Formulation::first_order_explicit;
  if (type == TSALPHA2) return Formulation::second_order_implicit;
  return Formulation::first_order_implicit;
}

} // namespace

PetscErrorCode RunDynamic(Simulation &s) {
  const Scene &scene = s.GetScene();
  MPI_Comm comm = s.Comm();
  PetscFunctionBeginUser;
  DynamicContext c;
  c.simulation = &s;
  c.coordinates = 3 * s.Lattice().OwnedCount();
  c.constraint_scale = 4.0 * s.Model().Constants().edge_stiffness;
  PetscCall(VecDuplicate(s.Positions(), &s.Velocities()));
  const double start_time = s.IsRestart() ? s.RestartHeader().time : 0.0;
  if (s.IsRestart())
    PetscCall(VecCopy(s.RestartVector("velocity"), s.Velocities()));
  else {
    PetscScalar *v;
    PetscCall(VecGetArray(s.Velocities(), &v));
    for (PetscInt q = 0; q < c.coordinates; ++q)
      v[q] = scene.initial_velocity[q % 3];
    PetscCall(VecRestoreArray(s.Velocities(), &v));
    PetscCall(s.Conditions().SetVelocities(s.Velocities(), 0.0));
    PetscCall(s.WriteFrame(0.0, s.Positions(), s.Velocities()));
  }

  // Integrator and step chosen before TSSetFromOptions so that the defaults fit the formulation.
  PetscCall(RegisterVerletTS());
  char type_name[64];
  PetscCall(PetscStrncpy(type_name, ts_type_verlet, sizeof(type_name)));
  PetscCall(PetscOptionsGetString(nullptr, nullptr, "-ts_type", type_name, sizeof(type_name), nullptr));
  c.formulation = FormulationOf(type_name);
  if (c.formulation == Formulation::second_order_implicit) {
    // TSALPHA2 uses the simulation's vectors as its solution: work on copies
    PetscCall(VecDuplicate(s.Positions(), &c.positions));
    PetscCall(VecDuplicate(s.Positions(), &c.velocity));
  } else {
    // the state lives in U = [x; v]: the simulation's vectors serve as the work vectors
    PetscCall(PetscObjectReference((PetscObject)s.Positions()));
    PetscCall(PetscObjectReference((PetscObject)s.Velocities()));
    c.positions = s.Positions();
    c.velocity = s.Velocities();
  }
  const bool is_explicit = c.formulation == Formulation::fused_verlet ||
                           c.formulation == Formulation::split_explicit ||
                           c.formulation == Formulation::first_order_explicit;
  const double omega = MaximumAngularFrequency(s.Model().Constants());
  const double verlet_limit = 2.0 / omega;
  RunSummary &summary = s.MutableSummary();
  summary.stable_dt = verlet_limit;

  if (scene.damping_stiffness > 0) {
    PetscCall(s.Model().CreateStiffnessMatrix(&c.reference_stiffness));
    PetscCall(s.Model().AssembleStiffness(s.Model().ReferencePositions(), c.reference_stiffness));
  }

  TS ts;
  PetscCall(TSCreate(comm, &ts));
  PetscCall(TSSetProblemType(ts, TS_NONLINEAR));
  PetscCall(TSSetType(ts, type_name));
  PetscCall(TSSetMaxTime(ts, 1.0));
  PetscCall(TSSetMaxSteps(ts, PETSC_MAX_INT));
  PetscCall(TSSetExactFinalTime(ts, TS_EXACTFINALTIME_MATCHSTEP));
  PetscCall(TSSetErrorIfStepFails(ts, PETSC_FALSE));
  PetscCall(TSSetMaxSNESFailures(ts, 10));
  Vec state = nullptr, residual = nullptr;
  switch (c.formulation) {
  case Formulation::fused_verlet:
    PetscCall(VecCreateMPI(comm, 2 * c.coordinates, PETSC_DETERMINE, &state));
    PetscCall(PackState(c, s.Positions(), s.Velocities(), state));
    PetscCall(VerletSetStepFunction(ts, VerletStep, &c));
    PetscCall(TSSetSolution(ts, state));
    break;
  case Formulation::split_explicit:
  case Formulation::first_order_explicit: {
    PetscCall(VecCreateMPI(comm, 2 * c.coordinates, PETSC_DETERMINE, &state));
    PetscCall(PackState(c, s.Positions(), s.Velocities(), state));
    if (c.formulation == Formulation::split_explicit) {
      PetscInt first;
      PetscCall(VecGetOwnershipRange(state, &first, nullptr));
      IS position_set, momentum_set;
      PetscCall(ISCreateStride(comm, c.coordinates, first, 1, &position_set));
      PetscCall(ISCreateStride(comm, c.coordinates, first + c.coordinates, 1, &momentum_set));
      PetscCall(TSRHSSplitSetIS(ts, "position", position_set));
      PetscCall(TSRHSSplitSetIS(ts, "momentum", momentum_set));
      PetscCall(ISDestroy(&position_set));
      PetscCall(ISDestroy(&momentum_set));
      PetscCall(TSRHSSplitSetRHSFunction(ts, "position", nullptr, PositionRate, &c));
      PetscCall(TSRHSSplitSetRHSFunction(ts, "momentum", nullptr, MomentumRate, &c));
      PetscCall(TSBasicSymplecticSetType(ts, TSBASICSYMPLECTICVELVERLET));
      if (scene.HasDamping()) {
        PetscCall(VecDuplicate(c.velocity, &c.cached_velocity));
        Vec cached = s.RestartVector("cached_velocity");
        PetscCall(VecCopy(cached ? cached : s.Velocities(), c.cached_velocity));
      }
    } else {
      PetscCall(TSSetRHSFunction(ts, nullptr, FirstOrderRightHandSide, &c));
    }
    PetscCall(TSSetSolution(ts, state));
    break;
  }
  case Formulation::second_order_implicit: {
    PetscCall(VecDuplicate(s.Positions(), &residual));
    PetscCall(s.Model().CreateStiffnessMatrix(&c.stiffness));
    PetscCall(TSSetI2Function(ts, residual, SecondOrderResidual, &c));
    PetscCall(TSSetI2Jacobian(ts, c.stiffness, c.stiffness, SecondOrderJacobian, &c));
    PetscCall(TS2SetSolution(ts, s.Positions(), s.Velocities()));
    break;
  }
  case Formulation::first_order_implicit: {
    PetscCall(VecCreateMPI(comm, 2 * c.coordinates, PETSC_DETERMINE, &state));
    PetscCall(PackState(c, s.Positions(), s.Velocities(), state));
    PetscCall(SetupFirstOrderImplicit(c, ts, state));
    PetscCall(TSSetSolution(ts, state));
    break;
  }
  }
  if (!is_explicit) {
    // Default linear solver of the implicit methods, as for static problems.
    SNES snes;
    KSP ksp;
    PetscCall(TSGetSNES(ts, &snes));
    PetscCall(SNESGetKSP(snes, &ksp));
    if (c.formulation == Formulation::second_order_implicit)
      PetscCall(SetDefaultLinearSolver(ksp, s, direct_solver_particle_limit_dynamic));
    const double force_scale = scene.material.young_modulus * scene.spacing * scene.spacing;
    PetscCall(SNESSetTolerances(snes, 1e-10 * force_scale, 1e-10, 1e-14, 50, PETSC_DEFAULT));
  }
  PetscBool dt_given;
  PetscReal dt;
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-ts_dt", &dt, &dt_given));
  PetscReal max_time = 1.0;
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-ts_max_time", &max_time, nullptr));
  if (!dt_given) dt = is_explicit ? 0.5 * verlet_limit : max_time / 200;
  PetscCall(TSSetTimeStep(ts, dt));
  if (s.IsRestart()) {
    PetscCall(TSSetTime(ts, start_time));
    PetscCall(TSSetStepNumber(ts, s.RestartHeader().step));
    c.restore_state =
        (c.formulation == Formulation::second_order_implicit && s.RestartVector("acceleration")) ||
        !s.RestartHeader().integrator_scalars.empty();
  }
  if (scene.checkpoint_interval > 0)
    c.next_checkpoint =
        (std::floor(start_time / scene.checkpoint_interval * (1 + 1e-12)) + 1) * scene.checkpoint_interval;
  PetscCall(TSSetApplicationContext(ts, &c));
  PetscCall(TSSetPostStep(ts, PostStep));
  PetscCall(TSSetPreStep(ts, PreStep));
  PetscCall(TSSetFromOptions(ts));
  PetscCall(CheckUnusedOptions(comm, true));
  {
    KSP ksp;
    PetscCall(ImplicitLinearSolver(c, ts, &ksp));
    if (ksp) PetscCall(ChooseNewtonMatrix(s, ksp));
  }
  PetscCall(TSGetTimeStep(ts, &dt));
  PetscCall(TSGetMaxTime(ts, &max_time));
  c.final_time = max_time;
  TSType type;
  PetscCall(TSGetType(ts, &type));
  std::string subtype;
  if (!std::strcmp(type, TSRK)) {
    TSRKType rk_type;
    PetscCall(TSRKGetType(ts, &rk_type));
    subtype = rk_type;
  } else if (!std::strcmp(type, TSBASICSYMPLECTIC)) {
    TSBasicSymplecticType symplectic_type = TSBASICSYMPLECTICVELVERLET;
    PetscCall(PetscOptionsGetString(nullptr, nullptr, "-ts_basicsymplectic_type", type_name,
                                    sizeof(type_name), nullptr));
    subtype = std::strcmp(type, TSBASICSYMPLECTIC) ? "" : symplectic_type;
    PetscBool given;
    PetscCall(PetscOptionsHasName(nullptr, nullptr, "-ts_basicsymplectic_type", &given));
    if (given) subtype = type_name;
  }
  summary.integrator = std::string(type) + (subtype.empty() ? "" : " " + subtype);
  {
    // Fixed steps: shorten dt slightly so that the run ends exactly at ts_max_time.
    TSAdapt adapt;
    PetscBool fixed;
    PetscCall(TSGetAdapt(ts, &adapt));
    PetscCall(PetscObjectTypeCompare((PetscObject)adapt, TSADAPTNONE, &fixed));
    if (fixed && dt > 0) {
      const double steps = std::ceil(max_time / dt * (1 - 1e-12));
      dt = max_time / steps;
      PetscCall(TSSetTimeStep(ts, dt));
      PetscInt max_steps;
      PetscCall(TSGetMaxSteps(ts, &max_steps));
      if (steps < max_steps) {
        PetscCall(TSSetMaxSteps(ts, (PetscInt)steps));
        c.step_cap = (PetscInt)steps;
        c.step_limit = max_steps;
      }
    }
  }
  summary.dt = dt;
  if (is_explicit) {
    const double bound = ExplicitStabilityBound(type, subtype);
    const double limit = bound / omega;
    summary.stable_dt = limit;
    PetscCall(s.Print("mss: explicit %s: dt = %.4g, estimated stable limit %.4g (omega_max = %.4g rad/s)\n",
                      summary.integrator.c_str(), dt, limit, omega));
    TSAdapt adapt;
    PetscCall(TSGetAdapt(ts, &adapt));
    PetscBool adaptive;
    PetscCall(PetscObjectTypeCompare((PetscObject)adapt, TSADAPTNONE, &adaptive));
    adaptive = (PetscBool)!adaptive;
    if (adaptive && limit > 0) PetscCall(TSAdaptSetStepLimits(adapt, PETSC_DEFAULT, limit));
    PetscCheck(
        scene.force_dt || (limit > 0 && dt <= limit), comm, PETSC_ERR_USER_INPUT,
        "ts_dt = %g exceeds the explicit stable limit %g of %s (omega_max = %g rad/s): reduce ts_dt, use an "
        "implicit ts_type (alpha2, bdf, beuler, theta), or pass -force_dt true",
        dt, limit, summary.integrator.c_str(), omega);
  } else {
    PetscCall(s.Print("mss: implicit %s: dt = %.4g (explicit Verlet limit would be %.4g)\n",
                      summary.integrator.c_str(), dt, verlet_limit));
  }

  for (const FaceCondition &face : scene.faces)
    if (face.kind != FaceKind::free) c.loading_end = std::max(c.loading_end, face.ramp);
  c.start_wall = MPI_Wtime();
  c.next_progress = c.start_wall + scene.progress_interval;
  TSConvergedReason reason;
  for (;;) {
    PetscCall(TSSolve(ts, state));
    PetscCall(TSGetConvergedReason(ts, &reason));
    // The step count that ends a fixed-step run at ts_max_time is a cap of ours, not the user's:
    // after a rejected step (the step was shortened) keep going until ts_max_time.
    PetscReal reached, step_size;
    PetscInt step_number;
    PetscCall(TSGetTime(ts, &reached));
    PetscCall(TSGetTimeStep(ts, &step_size));
    PetscCall(TSGetStepNumber(ts, &step_number));
    if (reason != TS_CONVERGED_ITS || c.step_cap == 0 || !c.failure.empty() || c.interrupted ||
        reached >= max_time - 1e-9 * step_size || step_size <= 0 || step_number >= c.step_limit)
      break;
    c.step_cap = std::min<PetscInt>(
        c.step_limit, step_number + (PetscInt)std::ceil((max_time - reached) / step_size * (1 - 1e-12)));
    PetscCall(TSSetMaxSteps(ts, c.step_cap));
  }
  PetscInt steps, rejected, nonlinear, linear;
  PetscReal time;
  PetscCall(TSGetStepNumber(ts, &steps));
  PetscCall(TSGetSolveTime(ts, &time));
  PetscCall(TSGetStepRejections(ts, &rejected));
  PetscCall(TSGetSNESIterations(ts, &nonlinear));
  PetscCall(TSGetKSPIterations(ts, &linear));
  PetscCall(TSGetTimeStep(ts, &dt));
  summary.steps = steps;
  summary.time = time;
  summary.rejected_steps = rejected;
  summary.nonlinear_iterations = nonlinear;
  summary.linear_iterations = linear;
  if (!c.failure.empty())
    summary.status = c.failure;
  else if (reason < 0) {
    char message[256];
    std::snprintf(message, sizeof(message), "time stepping failed at step %d, t = %.6g: %s", (int)steps,
                  (double)time, TSConvergedReasons[reason]);
    summary.status = message;
    PetscCall(s.Print("mss: %s\n", message));
  }
  // The state of the last step becomes the simulation's state.
  PetscCall(CurrentState(c, ts));
  PetscCall(VecCopy(c.positions, s.Positions()));
  PetscCall(VecCopy(c.velocity, s.Velocities()));

  PetscCall(TSDestroy(&ts));
  PetscCall(VecDestroy(&state));
  PetscCall(VecDestroy(&residual));
  PetscCall(VecDestroy(&c.positions));
  PetscCall(VecDestroy(&c.velocity));

  PetscCall(VecDestroy(&c.cached_velocity));
  PetscCall(MatDestroy(&c.reference_stiffness));
  PetscCall(MatDestroy(&c.stiffness));
  PetscCall(DestroyFirstOrderImplicit(c));
  for (Vec &v : c.history)
    PetscCall(VecDestroy(&v));
  for (Vec &v : c.state_vectors)
    PetscCall(VecDestroy(&v));
  if (c.interrupted) summary.status = "interrupted: " + c.failure;
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
