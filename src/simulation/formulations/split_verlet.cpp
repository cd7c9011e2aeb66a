// PETSc's TSBASICSYMPLECTIC (velocity Verlet by default) on U = [x; v] with a "position" split
// (gets v, returns dx/dt) and a "momentum" split (gets x, returns dv/dt = M^-1 (F - C v)). With
// damping, the momentum split uses the latest velocity the position split saw, kept in a vector
// of its own (and in checkpoints, for bitwise restarts).
#include "simulation/formulation.hpp"
#include "simulation/formulations/explicit_constraints.hpp"

namespace mss {

namespace {

class SplitVerletFormulation : public Formulation {
public:
  using Formulation::Formulation;
  ~SplitVerletFormulation() override {
    VecDestroy(&state_);
    VecDestroy(&cached_velocity_);
  }
  bool IsExplicit() const override { return true; }

  PetscErrorCode Setup(TS ts, const RestartData &restart, const LinearSolverSetup &) override {
    PetscInt first;
    IS position_set, momentum_set;
    MPI_Comm comm = system_.Lattice().Comm();
    PetscFunctionBeginUser;
    PetscCall(CreatePackedState(&state_));
    PetscCall(VecGetOwnershipRange(state_, &first, nullptr));
    PetscCall(ISCreateStride(comm, coordinates_, first, 1, &position_set));
    PetscCall(ISCreateStride(comm, coordinates_, first + coordinates_, 1, &momentum_set));
    PetscCall(TSRHSSplitSetIS(ts, "position", position_set));
    PetscCall(TSRHSSplitSetIS(ts, "momentum", momentum_set));
    PetscCall(ISDestroy(&position_set));
    PetscCall(ISDestroy(&momentum_set));
    PetscCall(TSRHSSplitSetRHSFunction(ts, "position", nullptr, PositionRate, this));
    PetscCall(TSRHSSplitSetRHSFunction(ts, "momentum", nullptr, MomentumRate, this));
    PetscCall(TSBasicSymplecticSetType(ts, TSBASICSYMPLECTICVELVERLET));
    if (system_.HasDamping()) {
      PetscCall(VecDuplicate(velocity_, &cached_velocity_));
      Vec cached = restart.Vector("cached_velocity");
      PetscCall(VecCopy(cached ? cached : velocity_, cached_velocity_));
    }
    PetscCall(TSSetSolution(ts, state_));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  PetscErrorCode AfterStep(TS ts, double time) override { return SetPrescribedMotion(system_, ts, time); }

  PetscErrorCode SaveState(TS, IntegratorCheckpoint &checkpoint) override {
    if (cached_velocity_) checkpoint.vectors.push_back({"cached_velocity", cached_velocity_});
    return PETSC_SUCCESS;
  }

private:
  static PetscErrorCode PositionRate(TS, PetscReal time, Vec velocity, Vec rate, void *context) {
    auto &f = FormulationOf<SplitVerletFormulation>(context);
    PetscFunctionBeginUser;
    PetscCall(VecCopy(velocity, rate));
    if (f.cached_velocity_) PetscCall(VecCopy(velocity, f.cached_velocity_));
    PetscCall(f.system_.Conditions().SetVelocities(rate, time));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  static PetscErrorCode MomentumRate(TS, PetscReal time, Vec positions, Vec rate, void *context) {
    auto &f = FormulationOf<SplitVerletFormulation>(context);
    PetscFunctionBeginUser;
    f.system_.MoveTools(time);
    PetscCall(VecCopy(positions, f.positions_));
    PetscCall(f.system_.ComputeAcceleration(
        f.positions_, f.cached_velocity_ ? f.cached_velocity_ : f.velocity_, f.forces_, rate));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  Vec state_ = nullptr, cached_velocity_ = nullptr;
};

} // namespace

std::unique_ptr<Formulation> CreateSplitVerletFormulation(MechanicalSystem &system, const Vec (&vectors)[3]) {
  return std::make_unique<SplitVerletFormulation>(system, vectors);
}

} // namespace mss
