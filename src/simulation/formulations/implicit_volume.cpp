// ts_type implicit_volume: the springs, gravity and damping explicit (leapfrog), the volume
// correction implicit through one pressure per cell (volume_pressure.hpp), so that the stable
// step is the springs' own, set by the shear modulus, whatever nu: the pressure waves that bound
// velocity Verlet at nu -> 1/2 are not resolved but damped. One step from (x, v), with
// F = F_springs(x) + F_gravity - b K0 v_h - G(x)^T p kept from the end of the previous step
// (mass damping a M v by the trapezoidal rule in the kicks, see Kick):
//   v_h = v + dt/2 (M^-1 F - a v),  y = x + dt v_h                   (p: the last pressure)
//   repeat pressure_iterations times:  r = V(y) - V0 - p / s,  dp = P^-1 r,  p += dp,
//                                      y -= dt^2 W G(x)^T dp
//   v_h = (y - x) / dt,  x = y,  F at x,  v = (v_h + dt/2 M^-1 F) / (1 + a dt/2).
// Without the volume term this is velocity Verlet (kick-drift-kick). In leapfrog form the volume
// force of the step is -G(x_n)^T p_{n+1}, its pressure found at the step's end: SHAKE's
// construction, with the compliance 1/s of the volume term. The pressure enters the next step
// as its starting value, so that an equilibrium is reached exactly (F = 0, V - V0 = p / s)
// whatever the iteration count; it and F are in checkpoints ("cell_pressure", "start_force") for
// bitwise restarts. A fixed iteration count, no tolerance test, keeps the arithmetic the same at
// every rank count.
// The tools' contact forces are implicit in the same way, particle by particle: the contact force
// f_n of each particle in contact at x is in F; after the drift, u = y - dt^2 W f_n is the
// position without it, and the particle is placed where y = u + dt^2 W f(y), f at y
// (SolveImplicit of ToolContact, after the drift and after every pressure iteration). Over the
// step the velocity then receives the contact force of the step's end (Moreau's treatment of
// contact), so the penalty stiffness does not bound the step; at rest F + f = 0 is again an exact
// equilibrium.
#include "simulation/formulation.hpp"
#include "simulation/formulations/explicit_constraints.hpp"
#include "simulation/formulations/verlet_ts.hpp"
#include "simulation/volume_pressure.hpp"

namespace mss {

namespace {

class ImplicitVolumeFormulation : public Formulation {
public:
  using Formulation::Formulation;
  ~ImplicitVolumeFormulation() override {
    VecDestroy(&state_);
    VecDestroy(&end_);
    VecDestroy(&work_);
    VecDestroy(&residual_);
    VecDestroy(&correction_);
    VecDestroy(&saved_pressure_);
    VecDestroy(&start_force_);
  }
  bool IsExplicit() const override { return true; }
  bool VolumeTermImplicit() const override { return true; }
  bool ContactTermImplicit() const override { return true; }
  double LargestPressure() const override { return largest_pressure_; }

  PetscErrorCode Setup(TS ts, const RestartData &restart, const LinearSolverSetup &) override {
    PetscFunctionBeginUser;
    PetscCall(pressure_.Setup(system_));
    PetscCall(CreatePackedState(&state_));
    PetscCall(VecDuplicate(positions_, &end_));
    PetscCall(VecDuplicate(positions_, &work_));
    PetscCall(VecDuplicate(positions_, &saved_pressure_));
    PetscCall(VecDuplicate(positions_, &start_force_));
    PetscCall(VecDuplicate(pressure_.Pressure(), &residual_));
    PetscCall(VecDuplicate(pressure_.Pressure(), &correction_));
    Vec saved = restart.Vector("cell_pressure"), force = restart.Vector("start_force");
    if (saved)
      PetscCall(pressure_.FromParticleVector(saved));
    else
      PetscCall(pressure_.SetFromPositions(positions_));
    if (saved && force) { // the continuous run's forces at the checkpoint's state, bit for bit
      PetscCall(VecCopy(force, start_force_));
      PetscCall(pressure_.SetGradients(positions_));
      start_valid_ = true;
      start_time_ = restart.header->time;
    }
    PetscCall(VecNorm(pressure_.Pressure(), NORM_INFINITY, &largest_pressure_));
    PetscBool given;
    PetscCall(PetscOptionsGetInt(nullptr, nullptr, "-pressure_iterations", &iterations_, &given));
    PetscCheck(iterations_ >= 1 && iterations_ <= 100, system_.Lattice().Comm(), PETSC_ERR_USER_INPUT,
               "pressure_iterations = %d is invalid: give a whole number from 1 to 100", (int)iterations_);
    PetscCall(VerletSetStepFunction(ts, Step, this));
    PetscCall(TSSetSolution(ts, state_));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  PetscErrorCode AfterStep(TS ts, double time) override { return SetPrescribedMotion(system_, ts, time); }

  // A separation in place: the new particles take their parents' state, the cells keep their
  // pressures; the pressure system is built and factored anew (the cells it reached no longer
  // share the particles they did), and the next step evaluates its start forces afresh, as after
  // a restart.
  PetscErrorCode ApplySeparation(TS ts, const DistributedLattice::SeparationUpdate &update) override {
    PetscFunctionBeginUser;
    PetscCall(CarryOwnStates(ts, update.copies, {}));
    PetscCall(pressure_.Rebuild());
    start_valid_ = false;
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  // A removal in place: the dropped particles at rest, the pressures of the cells left kept, the
  // pressure system closed up over the removed cells, built and factored anew, the start forces
  // evaluated afresh.
  PetscErrorCode ApplyRemoval(TS ts, const DistributedLattice::RemovalUpdate &update) override {
    PetscFunctionBeginUser;
    PetscCall(CarryOwnStates(ts, update.copies, update.dropped));
    PetscCall(pressure_.RemoveCells(update.cell_map));
    for (Vec *vector : {&residual_, &correction_}) {
      PetscCall(VecDestroy(vector));
      PetscCall(VecDuplicate(pressure_.Pressure(), vector));
    }
    start_valid_ = false;
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  PetscErrorCode SaveState(TS, IntegratorCheckpoint &checkpoint) override {
    PetscFunctionBeginUser;
    PetscCall(pressure_.ToParticleVector(saved_pressure_));
    checkpoint.vectors.push_back({"cell_pressure", saved_pressure_});
    if (start_valid_) checkpoint.vectors.push_back({"start_force", start_force_});
    PetscFunctionReturn(PETSC_SUCCESS);
  }

private:
  static PetscErrorCode Step(TS, PetscReal time, PetscReal step, Vec state, void *context) {
    return FormulationOf<ImplicitVolumeFormulation>(context).TakeStep(time, step, state);
  }

  // The forces at positions_ (ghosted) with the current pressure into start_force_ (stiffness
  // damping with velocity; mass damping is in the kicks), and the volume gradients there: what
  // the next step starts from.
  PetscErrorCode EvaluateStart(Vec velocity, double time) {
    const PetscScalar *p;
    PetscFunctionBeginUser;
    PetscCall(VecGetArrayRead(pressure_.Pressure(), &p));
    system_.MoveTools(time);
    PetscCall(system_.ComputeForces(positions_, nullptr, start_force_, nullptr, p));
    PetscCall(VecRestoreArrayRead(pressure_.Pressure(), &p));
    PetscCall(system_.AddStiffnessDampingForces(velocity, start_force_));
    PetscCall(pressure_.SetGradients(positions_));
    start_valid_ = true;
    start_time_ = time;
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  // A half kick with the mass damping a M v by the trapezoidal rule (second order, where the
  // explicit velocity of the damping term would make the scheme first order):
  //   opening: out = in + factor (M^-1 F - a in),  closing: out = (in + factor M^-1 F) / (1 + a factor).
  PetscErrorCode Kick(Vec in, double factor, bool opening, Vec out) const {
    const double a = system_.MassDamping();
    const PetscScalar *v, *force, *mass;
    PetscScalar *b;
    PetscFunctionBeginUser;
    PetscCall(VecGetArrayRead(in, &v));
    PetscCall(VecGetArrayRead(start_force_, &force));
    PetscCall(VecGetArrayRead(system_.LumpedMass(), &mass));
    PetscCall(VecGetArray(out, &b));
    for (PetscInt q = 0; q < coordinates_; ++q)
      b[q] = opening ? v[q] + factor * (force[q] / mass[q] - a * v[q])
                     : (v[q] + factor * force[q] / mass[q]) / (1 + a * factor);
    PetscCall(VecRestoreArray(out, &b));
    PetscCall(VecRestoreArrayRead(system_.LumpedMass(), &mass));
    PetscCall(VecRestoreArrayRead(start_force_, &force));
    PetscCall(VecRestoreArrayRead(in, &v));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  // Newton on the cell pressures with P: end_ (y) and the pressure updated in place; the implicit
  // contact after the drift and after each pressure iteration (contacts_: the forces in end_).
  PetscErrorCode CorrectPressure(double step) {
    PetscFunctionBeginUser;
    const bool contact = !system_.Tools().Empty();
    if (contact)
      PetscCall(system_.Tools().SolveImplicit(end_, pressure_.InverseMass(), step * step, contacts_));
    for (PetscInt iteration = 0; iteration < iterations_; ++iteration) {
      PetscCall(pressure_.Residual(end_, residual_));
      PetscCall(pressure_.Solve(residual_, correction_));
      PetscCall(VecAXPY(pressure_.Pressure(), 1.0, correction_));
      PetscCall(pressure_.Displace(correction_, end_, work_));
      if (contact)
        PetscCall(system_.Tools().SolveImplicit(end_, pressure_.InverseMass(), step * step, contacts_));
    }
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  // Kick-drift-kick: v_h = v + dt/2 M^-1 F, y = x + dt v_h, pressure correction of y, then
  // v_h = (y - x) / dt, F at y (damping with v_h), v = v_h + dt/2 M^-1 F.
  PetscErrorCode TakeStep(double time, double step, Vec state) {
    PetscFunctionBeginUser;
    PetscCall(pressure_.SetStep(step));
    PetscCall(Unpack(state, positions_, velocity_));
    if (!(start_valid_ && start_time_ == time)) PetscCall(EvaluateStart(velocity_, time));
    PetscCall(Kick(velocity_, 0.5 * step, true, velocity_));
    PetscCall(VecWAXPY(end_, step, velocity_, positions_));
    PetscCall(system_.Conditions().SetPositions(end_, time + step, 0.0, false));
    if (!system_.Tools()
             .Empty()) { // the contact forces in F (tools at the step's start), then the tools at its end
      system_.MoveTools(time);
      PetscCall(system_.Tools().CollectForces(positions_, contacts_));
      system_.MoveTools(time + step);
    }
    PetscCall(CorrectPressure(step));
    PetscCall(VecWAXPY(velocity_, -1.0, positions_, end_)); // dt v_h
    PetscCall(VecScale(velocity_, 1.0 / step));
    PetscCall(system_.Conditions().SetVelocities(velocity_, time + step));
    PetscCall(VecCopy(end_, positions_));
    PetscCall(EvaluateStart(velocity_, time + step));
    PetscCall(Kick(velocity_, 0.5 * step, false, velocity_));
    PetscCall(Pack(positions_, velocity_, state));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  VolumePressure pressure_;
  PetscInt iterations_ = 2;
  PetscReal largest_pressure_ = 0;
  Vec state_ = nullptr, end_ = nullptr, work_ = nullptr, saved_pressure_ = nullptr, start_force_ = nullptr;
  bool start_valid_ = false; ///< start_force_ and the gradients belong to the state at start_time_
  double start_time_ = 0;
  Vec residual_ = nullptr, correction_ = nullptr;
  std::vector<ParticleContactForce> contacts_; ///< the contact forces in end_ (implicit contact)
};

} // namespace

std::unique_ptr<Formulation> CreateImplicitVolumeFormulation(MechanicalSystem &system,
                                                             const Vec (&vectors)[3]) {
  return std::make_unique<ImplicitVolumeFormulation>(system, vectors);
}

} // namespace mss
