// Generalized-alpha (TSALPHA2) on M a + C v = F(x, t) with unknowns x and v. The residual is
// M a + C v - F(x); constrained rows: scale (x - x_prescribed(t)). The forces are evaluated with
// the constrained positions at their prescribed values, so the free rows do not depend on the
// constrained unknowns: the Newton matrix K + shift_v C + shift_a M with those rows and columns
// replaced is then exact (and symmetric, as CG needs), also while a plate moves and the Newton
// iterate still lags behind it. Checkpoints carry TSALPHA2's private state (integrator_state.hpp).
#include "simulation/formulation.hpp"
#include "simulation/formulations/integrator_state.hpp"

namespace mss {

namespace {

class GeneralizedAlphaFormulation : public Formulation {
public:
  using Formulation::Formulation;
  ~GeneralizedAlphaFormulation() override {
    VecDestroy(&solution_positions_);
    VecDestroy(&solution_velocity_);
    VecDestroy(&residual_);
    MatDestroy(&matrix_);
    for (Vec &v : saved_)
      VecDestroy(&v);
  }
  bool IsExplicit() const override { return false; }

  PetscErrorCode Setup(TS ts, const RestartData &, const LinearSolverSetup &linear_solver) override {
    PetscFunctionBeginUser;
    // TSALPHA2 uses the given vectors as its solution: the formulation works on copies
    solution_positions_ = positions_;
    solution_velocity_ = velocity_;
    PetscCall(VecDuplicate(solution_positions_, &positions_));
    PetscCall(VecDuplicate(solution_positions_, &velocity_));
    PetscCall(VecDuplicate(solution_positions_, &residual_));
    PetscCall(system_.CreateMatrix(&matrix_));
    PetscCall(TSSetI2Function(ts, residual_, Residual, this));
    PetscCall(TSSetI2Jacobian(ts, matrix_, matrix_, Jacobian, this));
    PetscCall(TS2SetSolution(ts, solution_positions_, solution_velocity_));
    KSP ksp;
    PetscCall(LinearSolver(ts, &ksp));
    PetscCall(linear_solver(ksp));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  PetscErrorCode LoadState(TS ts) override {
    Vec positions, velocity;
    PetscFunctionBeginUser;
    PetscCall(TS2GetSolution(ts, &positions, &velocity));
    PetscCall(VecCopy(positions, positions_));
    PetscCall(VecCopy(velocity, velocity_));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  PetscErrorCode LinearSolver(TS ts, KSP *ksp) override {
    SNES snes;
    PetscFunctionBeginUser;
    PetscCall(TSGetSNES(ts, &snes));
    PetscCall(SNESGetKSP(snes, ksp));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  bool HasState(const RestartData &restart) const override {
    return restart.Vector("acceleration") != nullptr;
  }

  PetscErrorCode SaveState(TS ts, IntegratorCheckpoint &checkpoint) override {
    bool accessible;
    PetscFunctionBeginUser;
    PetscCall(Alpha2StateAccessible(ts, &accessible));
    if (!accessible) PetscFunctionReturn(PETSC_SUCCESS);
    for (Vec &v : saved_)
      if (!v) PetscCall(VecDuplicate(velocity_, &v));
    PetscCall(GetAlpha2State(ts, saved_[0], saved_[1], saved_[2], &checkpoint.previous_time));
    checkpoint.vectors.push_back({"acceleration", saved_[0]});
    checkpoint.vectors.push_back({"previous_position", saved_[1]});
    checkpoint.vectors.push_back({"previous_velocity", saved_[2]});
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  PetscErrorCode RestoreState(TS ts, const RestartData &restart) override {
    bool accessible;
    PetscFunctionBeginUser;
    PetscCall(Alpha2StateAccessible(ts, &accessible));
    if (!accessible)
      PetscCall(
          PetscPrintf(system_.Lattice().Comm(),
                      "mss: warning: cannot restore the integrator's state in this PETSc: the restart starts "
                      "it afresh (not bitwise identical)\n"));
    else
      PetscCall(SetAlpha2State(ts, restart.Vector("acceleration"), restart.Vector("previous_position"),
                               restart.Vector("previous_velocity"), restart.header->previous_time));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

protected:
  PetscErrorCode StoreState(TS) override {
    PetscFunctionBeginUser;
    PetscCall(VecCopy(positions_, solution_positions_));
    PetscCall(VecCopy(velocity_, solution_velocity_));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  // The Newton matrix on the changed pattern (the linear solver sets itself up anew with it).
  PetscErrorCode RebuildOperators(TS ts) override {
    PetscFunctionBeginUser;
    PetscCall(MatDestroy(&matrix_));
    PetscCall(system_.CreateMatrix(&matrix_));
    PetscCall(TSSetI2Jacobian(ts, matrix_, matrix_, Jacobian, this));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

private:
  static PetscErrorCode Residual(TS, PetscReal time, Vec positions, Vec velocity, Vec acceleration,
                                 Vec residual, void *context) {
    auto &f = FormulationOf<GeneralizedAlphaFormulation>(context);
    const MechanicalSystem &system = f.system_;
    PetscFunctionBeginUser;
    PetscCall(VecCopy(positions, f.positions_));
    PetscCall(system.Conditions().SetPositions(f.positions_, time, 0.0, false));
    f.system_.MoveTools(time);
    PetscCall(system.ComputeForces(f.positions_, velocity, f.forces_));
    PetscCall(VecPointwiseMult(residual, system.LumpedMass(), acceleration));
    PetscCall(VecAXPY(residual, -1.0, f.forces_));
    PetscCall(system.Conditions().SetConstraintResidual(positions, time, 0.0, false, system.ConstraintScale(),
                                                        residual));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  static PetscErrorCode Jacobian(TS, PetscReal time, Vec positions, Vec, Vec, PetscReal shift_velocity,
                                 PetscReal shift_acceleration, Mat jacobian, Mat preconditioner,
                                 void *context) {
    auto &f = FormulationOf<GeneralizedAlphaFormulation>(context);
    PetscFunctionBeginUser;
    PetscCall(VecCopy(positions, f.positions_));
    PetscCall(f.system_.Conditions().SetPositions(f.positions_, time, 0.0, false));
    f.system_.MoveTools(time);
    PetscCall(
        f.system_.AssembleNewtonMatrix(f.positions_, shift_acceleration, shift_velocity, preconditioner));
    if (jacobian != preconditioner) {
      PetscCall(MatAssemblyBegin(jacobian, MAT_FINAL_ASSEMBLY));
      PetscCall(MatAssemblyEnd(jacobian, MAT_FINAL_ASSEMBLY));
    }
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  Vec solution_positions_ = nullptr, solution_velocity_ = nullptr; ///< TSALPHA2's solution
  Vec residual_ = nullptr;
  Mat matrix_ = nullptr;
  Vec saved_[3] = {nullptr, nullptr, nullptr}; ///< checkpoint: A, X_{n-1}, V_{n-1}
};

} // namespace

std::unique_ptr<Formulation> CreateGeneralizedAlphaFormulation(MechanicalSystem &system,
                                                               const Vec (&vectors)[3]) {
  return std::make_unique<GeneralizedAlphaFormulation>(system, vectors);
}

} // namespace mss
