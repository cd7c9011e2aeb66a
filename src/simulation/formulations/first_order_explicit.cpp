// Explicit Runge-Kutta, Euler and SSP methods on U = [x; v] with U' = [v; M^-1 (F(x) - C v)]; the
// constrained coordinates' dx/dt is the ramp rate of their prescribed motion.
#include "simulation/formulation.hpp"
#include "simulation/formulations/explicit_constraints.hpp"

namespace mss {

namespace {

class FirstOrderExplicitFormulation : public Formulation {
public:
  using Formulation::Formulation;
  ~FirstOrderExplicitFormulation() override {
    VecDestroy(&state_);
    VecDestroy(&acceleration_);
  }
  bool IsExplicit() const override { return true; }

  PetscErrorCode Setup(TS ts, const RestartData &, const LinearSolverSetup &) override {
    PetscFunctionBeginUser;
    PetscCall(CreatePackedState(&state_));
    PetscCall(VecDuplicate(velocity_, &acceleration_));
    PetscCall(TSSetRHSFunction(ts, nullptr, RightHandSide, this));
    PetscCall(TSSetSolution(ts, state_));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  PetscErrorCode AfterStep(TS ts, double time) override { return SetPrescribedMotion(system_, ts, time); }

private:
  static PetscErrorCode RightHandSide(TS, PetscReal time, Vec state, Vec rate, void *context) {
    auto &f = FormulationOf<FirstOrderExplicitFormulation>(context);
    PetscFunctionBeginUser;
    PetscCall(f.Unpack(state, f.positions_, f.velocity_));
    f.system_.MoveTools(time);
    PetscCall(f.system_.ComputeAcceleration(f.positions_, f.velocity_, f.forces_, f.acceleration_));
    PetscCall(f.system_.Conditions().SetVelocities(f.velocity_, time)); // dx/dt of constrained = ramp rate
    PetscCall(f.Pack(f.velocity_, f.acceleration_, rate));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  Vec state_ = nullptr, acceleration_ = nullptr;
};

} // namespace

std::unique_ptr<Formulation> CreateFirstOrderExplicitFormulation(MechanicalSystem &system,
                                                                 const Vec (&vectors)[3]) {
  return std::make_unique<FirstOrderExplicitFormulation>(system, vectors);
}

} // namespace mss
