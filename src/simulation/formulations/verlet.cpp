// The default explicit formulation: mss's velocity Verlet TS type (verlet_ts.hpp) on U = [x; v],
// drift-kick-drift with one fused step function:
//   x_h = x + dt/2 v (constrained coordinates: prescribed at t + dt/2),
//   v  += dt M^-1 (F(x_h) - C v),   x = x_h + dt/2 v,
// in one pass over the particles after the force evaluation, which also writes the next step's
// midpoint x + dt/2 v into the ghosted position vector (the same arithmetic as computing it at
// the start of the next step, so results do not depend on whether it was kept). LoadState
// overwrites that vector, which makes the next step compute the midpoint afresh. Damping uses the
// velocity at the start of the step (as the basicsymplectic split does); the constrained
// coordinates of x and v are set to the prescribed motion after the step.
#include "simulation/formulation.hpp"
#include "simulation/formulations/explicit_constraints.hpp"
#include "simulation/formulations/kick_and_drift.hpp"
#include "simulation/formulations/verlet_ts.hpp"

#include <vector>

namespace mss {

namespace {

class VerletFormulation : public Formulation {
public:
  using Formulation::Formulation;
  ~VerletFormulation() override {
    VecDestroy(&state_);
    VecDestroy(&inverse_mass_);
  }
  bool IsExplicit() const override { return true; }

  PetscErrorCode Setup(TS ts, const RestartData &, const LinearSolverSetup &) override {
    PetscFunctionBeginUser;
    PetscCall(CreatePackedState(&state_));
    // 1/m once: a division per coordinate and step cost as much as the rest of the pass
    PetscCall(VecDuplicate(system_.LumpedMass(), &inverse_mass_));
    PetscCall(VecCopy(system_.LumpedMass(), inverse_mass_));
    PetscCall(VecReciprocal(inverse_mass_));
    PetscCall(BuildParticleInverseMasses());
    PetscCall(VerletSetStepFunction(ts, Step, this));
    PetscCall(TSSetSolution(ts, state_));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  PetscErrorCode LoadState(TS ts) override {
    midpoint_valid_ = false; // positions_ held the midpoint
    return Formulation::LoadState(ts);
  }

  PetscErrorCode AfterStep(TS ts, double time) override { return SetPrescribedMotion(system_, ts, time); }

  PetscErrorCode ApplySeparation(TS ts, const DistributedLattice::SeparationUpdate &update) override {
    PetscFunctionBeginUser;
    PetscCall(CarryOwnStates(ts, update.copies, {}));
    PetscCall(UpdateInverseMasses(update.particles));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  PetscErrorCode ApplyRemoval(TS ts, const DistributedLattice::RemovalUpdate &update) override {
    PetscFunctionBeginUser;
    PetscCall(CarryOwnStates(ts, update.copies, update.dropped));
    PetscCall(UpdateInverseMasses(update.particles));
    PetscCall(UpdateInverseMasses(update.dropped));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

private:
  static PetscErrorCode Step(TS, PetscReal time, PetscReal step, Vec state, void *context) {
    return FormulationOf<VerletFormulation>(context).TakeStep(time, step, state);
  }

  // 1/m at the given local slots (the owned ones) from the system's lumped masses.
  PetscErrorCode UpdateInverseMasses(const std::vector<PetscInt> &particles) {
    const PetscScalar *mass;
    PetscScalar *inverse_mass;
    PetscFunctionBeginUser;
    PetscCall(VecGetArrayRead(system_.LumpedMass(), &mass));
    PetscCall(VecGetArray(inverse_mass_, &inverse_mass));
    for (PetscInt p : particles) { // as VecReciprocal: 0 stays 0
      for (int d = 0; d < 3 && 3 * p < coordinates_; ++d)
        inverse_mass[3 * p + d] = mass[3 * p + d] != 0.0 ? 1.0 / mass[3 * p + d] : 0.0;
      if (3 * p < coordinates_ && !particle_inverse_mass_.empty())
        particle_inverse_mass_[p] = inverse_mass[3 * p];
    }
    PetscCall(VecRestoreArray(inverse_mass_, &inverse_mass));
    PetscCall(VecRestoreArrayRead(system_.LumpedMass(), &mass));
    midpoint_valid_ = false;
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  // One 1/m per particle for the streaming pass (arrays of streaming_coordinates and more: 8 bytes
  // per particle instead of 24 read each step), built at set-up from the per-coordinate ones (a
  // particle's 3 coordinates have one lumped mass; checked here) and kept by UpdateInverseMasses;
  // left empty on smaller arrays.
  PetscErrorCode BuildParticleInverseMasses() {
    const PetscScalar *inverse_mass;
    PetscFunctionBeginUser;
    particle_inverse_mass_.clear();
    if (coordinates_ < streaming_coordinates) PetscFunctionReturn(PETSC_SUCCESS);
    PetscCall(VecGetArrayRead(inverse_mass_, &inverse_mass));
    particle_inverse_mass_.resize(coordinates_ / 3);
    bool uniform = true;
    for (PetscInt p = 0; p < coordinates_ / 3; ++p) {
      particle_inverse_mass_[p] = inverse_mass[3 * p];
      uniform &=
          inverse_mass[3 * p + 1] == inverse_mass[3 * p] && inverse_mass[3 * p + 2] == inverse_mass[3 * p];
    }
    PetscCall(VecRestoreArrayRead(inverse_mass_, &inverse_mass));
    PetscCheck(uniform, PETSC_COMM_SELF, PETSC_ERR_PLIB, "a particle's coordinates differ in lumped mass");
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  // x_h = x + dt/2 v unless the previous step left it in positions_; with damping also v_0.
  PetscErrorCode Midpoint(double time, double step, Vec state, bool damped) {
    const PetscReal half = 0.5 * step;
    PetscScalar *u, *midpoint, *start_velocity = nullptr;
    PetscFunctionBeginUser;
    // With damping the start velocity is read afresh (the prescribed motion set after a step
    // changes the constrained velocities, which stiffness damping couples to the free ones).
    if (damped || !(midpoint_valid_ && midpoint_time_ == time && midpoint_step_ == step)) {
      PetscCall(VecGetArray(state, &u));
      PetscCall(VecGetArray(positions_, &midpoint));
      if (damped) PetscCall(VecGetArray(velocity_, &start_velocity));
      for (PetscInt q = 0; q < coordinates_; ++q) {
        midpoint[q] = u[q] + half * u[coordinates_ + q];
        if (damped) start_velocity[q] = u[coordinates_ + q];
      }
      if (damped) PetscCall(VecRestoreArray(velocity_, &start_velocity));
      PetscCall(VecRestoreArray(positions_, &midpoint));
      PetscCall(VecRestoreArray(state, &u));
    }
    midpoint_valid_ = false;
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  // From 4 MiB of positions (the step's 7 arrays of that size then fill the 32 MiB L3 cache of
  // the machine this was measured on) the Verlet pass writes them by streaming stores: they are
  // not read again within a step, so their cache lines need not be read before the write nor kept
  // in the cache the force loop needs next. On smaller arrays the stores and their fence cost more
  // than they save.
  static constexpr PetscInt streaming_coordinates = (4 << 20) / sizeof(PetscScalar);

  PetscErrorCode TakeStep(double time, double step, Vec state) {
    const PetscReal half = 0.5 * step;
    const PetscInt n = coordinates_;
    const bool damped = system_.HasDamping();
    PetscFunctionBeginUser;
    PetscCall(Midpoint(time, step, state, damped));
    PetscCall(system_.Conditions().SetPositions(positions_, time + half, 0.0, false));
    system_.MoveTools(time + half);
    PetscCall(system_.ComputeForces(positions_, damped ? velocity_ : nullptr, forces_));
    const PetscScalar *force, *inverse_mass;
    PetscScalar *u, *midpoint;
    PetscCall(VecGetArray(state, &u));
    PetscCall(VecGetArrayRead(forces_, &force));
    PetscCall(VecGetArrayRead(inverse_mass_, &inverse_mass));
    PetscCall(VecGetArray(positions_, &midpoint));
    KickAndDriftArrays arrays;
    arrays.step = step, arrays.half = half;
    arrays.force = force, arrays.inverse_mass = inverse_mass;
    // arrays larger than the caches: one 1/m per particle, the positions by streaming stores
    arrays.particle_inverse_mass = particle_inverse_mass_.empty() ? nullptr : particle_inverse_mass_.data();
    arrays.velocity = u + n, arrays.position = u, arrays.midpoint = midpoint;
    KickAndDrift(ActiveSimdPath(), n, arrays);
    PetscCall(VecRestoreArray(positions_, &midpoint));
    PetscCall(VecRestoreArrayRead(inverse_mass_, &inverse_mass));
    PetscCall(VecRestoreArrayRead(forces_, &force));
    PetscCall(VecRestoreArray(state, &u));
    midpoint_valid_ = true;
    midpoint_time_ = time + step; // the next step starts where TSStep_Verlet puts ts->ptime
    midpoint_step_ = step;
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  Vec state_ = nullptr, inverse_mass_ = nullptr; ///< inverse_mass_: 1 / lumped mass per coordinate
  std::vector<double> particle_inverse_mass_;    ///< per particle, for the streaming pass (or empty)
  bool midpoint_valid_ = false; ///< positions_ holds the midpoint of the step at midpoint_time_
  double midpoint_time_ = 0, midpoint_step_ = 0;
};

} // namespace

std::unique_ptr<Formulation> CreateVerletFormulation(MechanicalSystem &system, const Vec (&vectors)[3]) {
  return std::make_unique<VerletFormulation>(system, vectors);
}

} // namespace mss
