// First-order implicit methods (beuler, theta/Crank-Nicolson, bdf, ...) on U = [x; v]:
//   G_x = dx/dt - v                     (constrained: dx/dt - ramp rate)
//   G_v = M dv/dt + C v - F(x)          (constrained: M dv/dt)
// The Jacobian dG/dU + shift dG/dU' = [[s I, -I], [K, s M + C]] is applied matrix-free
// (a MATSHELL on the 6n unknowns) and preconditioned by eliminating dv exactly:
//   (K + s (s M + C)) dx = r_v + (s M + C) r_x,   dv = s dx - r_x,
// a particle-sized symmetric system solved by an inner KSP (prefix schur_; MUMPS or GAMG).
// Checkpoints carry TSBDF's step history (integrator_state.hpp).
#include "simulation/formulation.hpp"
#include "simulation/formulations/integrator_state.hpp"

namespace mss {

namespace {

bool IsBdf(TS ts) {
  PetscBool is_bdf = PETSC_FALSE;
  PetscObjectTypeCompare((PetscObject)ts, TSBDF, &is_bdf);
  return is_bdf;
}

class FirstOrderImplicitFormulation : public Formulation {
public:
  using Formulation::Formulation;
  ~FirstOrderImplicitFormulation() override {
    KSPDestroy(&inner_);
    MatDestroy(&stiffness_);
    MatDestroy(&schur_);
    for (Vec *v : {&state_, &work_x_, &work_v_, &work_y_, &work_z_, &work_w_})
      VecDestroy(v);
    for (Vec &v : saved_)
      VecDestroy(&v);
  }
  bool IsExplicit() const override { return false; }

  PetscErrorCode Setup(TS ts, const RestartData &, const LinearSolverSetup &linear_solver) override {
    PetscFunctionBeginUser;
    PetscCall(CreatePackedState(&state_));
    PetscCall(system_.CreateMatrix(&stiffness_));
    PetscCall(system_.CreateMatrix(&schur_));
    for (Vec *v : {&work_x_, &work_v_, &work_y_, &work_z_, &work_w_})
      PetscCall(VecDuplicate(velocity_, v));
    Mat jacobian;
    PetscInt local;
    PetscCall(VecGetLocalSize(state_, &local));
    PetscCall(MatCreateShell(system_.Lattice().Comm(), local, local, PETSC_DETERMINE, PETSC_DETERMINE, this,
                             &jacobian));
    PetscCall(MatShellSetOperation(jacobian, MATOP_MULT, (void (*)(void))JacobianMultiply));
    Vec residual;
    PetscCall(VecDuplicate(state_, &residual));
    PetscCall(TSSetIFunction(ts, residual, Residual, this));
    PetscCall(TSSetIJacobian(ts, jacobian, jacobian, Jacobian, this));
    PetscCall(VecDestroy(&residual));
    PetscCall(MatDestroy(&jacobian));
    PetscCall(SetupOuterSolver(ts));
    PetscCall(KSPCreate(system_.Lattice().Comm(), &inner_));
    PetscCall(KSPSetOptionsPrefix(inner_, "schur_"));
    PetscCall(linear_solver(inner_));
    PetscCall(KSPSetFromOptions(inner_));
    PetscCall(TSSetSolution(ts, state_));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  PetscErrorCode LinearSolver(TS, KSP *ksp) override {
    *ksp = inner_;
    return PETSC_SUCCESS;
  }

  bool HasState(const RestartData &restart) const override {
    return !restart.header->integrator_scalars.empty();
  }
  PetscErrorCode SaveState(TS ts, IntegratorCheckpoint &checkpoint) override;
  PetscErrorCode RestoreState(TS ts, const RestartData &restart) override;

protected:
  // K and the Schur matrix on the changed pattern (the inner solver sets itself up anew with them).
  PetscErrorCode RebuildOperators(TS) override {
    PetscFunctionBeginUser;
    for (Mat *matrix : {&stiffness_, &schur_}) {
      PetscCall(MatDestroy(matrix));
      PetscCall(system_.CreateMatrix(matrix));
    }
    PetscFunctionReturn(PETSC_SUCCESS);
  }

private:
  /// GMRES on the 6n unknowns, preconditioned by the velocity elimination.
  PetscErrorCode SetupOuterSolver(TS ts) {
    SNES snes;
    KSP ksp;
    PC pc;
    PetscFunctionBeginUser;
    PetscCall(TSGetSNES(ts, &snes));
    PetscCall(SNESGetKSP(snes, &ksp));
    PetscCall(KSPSetType(ksp, KSPGMRES));
    PetscCall(KSPSetTolerances(ksp, 1e-10, PETSC_DEFAULT, PETSC_DEFAULT, 100));
    PetscCall(KSPGetPC(ksp, &pc));
    PetscCall(PCSetType(pc, PCSHELL));
    PetscCall(PCShellSetContext(pc, this));
    PetscCall(PCShellSetApply(pc, EliminateVelocity));
    PetscCall(PCShellSetName(pc, "mss Schur elimination of the velocity"));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  static PetscErrorCode Residual(TS, PetscReal time, Vec state, Vec state_rate, Vec residual, void *context);
  static PetscErrorCode Jacobian(TS, PetscReal, Vec state, Vec, PetscReal shift, Mat jacobian, Mat,
                                 void *context);
  static PetscErrorCode JacobianMultiply(Mat jacobian, Vec input, Vec output);
  static PetscErrorCode EliminateVelocity(PC pc, Vec residual, Vec correction);

  double shift_ = 0;
  Vec state_ = nullptr;
  Mat stiffness_ = nullptr; ///< K(x) of the latest Jacobian
  Mat schur_ = nullptr;     ///< K + s (s M + C), constrained rows and columns -> scale
  KSP inner_ = nullptr;
  Vec work_x_ = nullptr, work_v_ = nullptr, work_y_ = nullptr, work_z_ = nullptr, work_w_ = nullptr;
  std::vector<Vec> saved_; ///< checkpoint: BDF history, x and v of each past solution
};

PetscErrorCode FirstOrderImplicitFormulation::Residual(TS, PetscReal time, Vec state, Vec state_rate,
                                                       Vec residual, void *context) {
  auto &f = FormulationOf<FirstOrderImplicitFormulation>(context);
  const MechanicalSystem &system = f.system_;
  PetscFunctionBeginUser;
  Vec rate_x = f.work_x_, rate_v = f.work_v_, gx = f.work_y_, gv = f.work_z_, inertia = f.work_w_;
  PetscCall(f.Unpack(state, f.positions_, f.velocity_));
  PetscCall(f.Unpack(state_rate, rate_x, rate_v));
  // G_x = dx/dt - v (constrained: dx/dt - ramp rate)
  PetscCall(system.Conditions().SetVelocities(f.velocity_, time));
  PetscCall(VecWAXPY(gx, -1.0, f.velocity_, rate_x));
  PetscCall(f.Unpack(state, f.positions_, f.velocity_)); // restore v
  // G_v = M dv/dt + C v - F(x) (constrained: M dv/dt)
  f.system_.MoveTools(time);
  PetscCall(system.ComputeForces(f.positions_, f.velocity_, f.forces_));
  PetscCall(VecPointwiseMult(inertia, system.LumpedMass(), rate_v));
  PetscCall(VecWAXPY(gv, -1.0, f.forces_, inertia));
  PetscCall(system.Conditions().CopyConstrained(inertia, gv));
  PetscCall(f.Pack(gx, gv, residual));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode FirstOrderImplicitFormulation::Jacobian(TS, PetscReal time, Vec state, Vec, PetscReal shift,
                                                       Mat jacobian, Mat, void *context) {
  auto &f = FormulationOf<FirstOrderImplicitFormulation>(context);
  PetscFunctionBeginUser;
  f.shift_ = shift;
  PetscCall(f.Unpack(state, f.positions_, f.velocity_));
  f.system_.MoveTools(time);
  PetscCall(f.system_.AssembleStiffness(f.positions_, f.stiffness_));
  PetscCall(MatCopy(f.stiffness_, f.schur_, SAME_NONZERO_PATTERN));
  PetscCall(f.system_.AddMassAndDamping(shift * shift, shift, f.schur_)); // K + s (s M + C)
  PetscCall(KSPSetOperators(f.inner_, f.schur_, f.schur_));
  PetscCall(MatAssemblyBegin(jacobian, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(jacobian, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode FirstOrderImplicitFormulation::JacobianMultiply(Mat jacobian, Vec input, Vec output) {
  FirstOrderImplicitFormulation *f;
  PetscFunctionBeginUser;
  PetscCall(MatShellGetContext(jacobian, &f));
  const BoundaryConditions &conditions = f->system_.Conditions();
  Vec dx, dv, yx, yv, scaled;
  PetscCall(VecDuplicate(f->work_x_, &dx));
  PetscCall(VecDuplicate(f->work_x_, &dv));
  PetscCall(VecDuplicate(f->work_x_, &yx));
  PetscCall(VecDuplicate(f->work_x_, &yv));
  PetscCall(VecDuplicate(f->work_x_, &scaled));
  PetscCall(f->Unpack(input, dx, dv));
  // y_x = s dx - dv ; constrained: s dx
  PetscCall(VecWAXPY(yx, -1.0, dv, dx));
  PetscCall(VecAXPBY(yx, f->shift_ - 1.0, 1.0, dx));
  PetscCall(VecCopy(dx, scaled));
  PetscCall(VecScale(scaled, f->shift_));
  PetscCall(conditions.CopyConstrained(scaled, yx));
  // y_v = K dx + (s M + C) dv ; constrained: s M dv
  PetscCall(MatMult(f->stiffness_, dx, yv));
  PetscCall(f->system_.ApplyMassAndDamping(f->shift_, dv, scaled, f->work_z_));
  PetscCall(VecAXPY(yv, 1.0, scaled));
  PetscCall(VecPointwiseMult(scaled, f->system_.LumpedMass(), dv));
  PetscCall(VecScale(scaled, f->shift_));
  PetscCall(conditions.CopyConstrained(scaled, yv));
  PetscCall(f->Pack(yx, yv, output));
  for (Vec *v : {&dx, &dv, &yx, &yv, &scaled})
    PetscCall(VecDestroy(v));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode FirstOrderImplicitFormulation::EliminateVelocity(PC pc, Vec residual, Vec correction) {
  FirstOrderImplicitFormulation *f;
  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &f));
  const BoundaryConditions &conditions = f->system_.Conditions();
  Vec rx, rv, dx, dv, right_hand_side;
  for (Vec *v : {&rx, &rv, &dx, &dv, &right_hand_side})
    PetscCall(VecDuplicate(f->work_x_, v));
  PetscCall(f->Unpack(residual, rx, rv));
  // right-hand side r_v + (s M + C) r_x on free rows, 0 on constrained rows
  PetscCall(VecCopy(rx, f->work_v_));
  PetscCall(conditions.SetConstrained(f->work_v_, 0.0));
  PetscCall(f->system_.ApplyMassAndDamping(f->shift_, f->work_v_, right_hand_side, f->work_z_));
  PetscCall(VecAXPY(right_hand_side, 1.0, rv));
  PetscCall(conditions.SetConstrained(right_hand_side, 0.0));
  PetscCall(KSPSolve(f->inner_, right_hand_side, dx));
  // constrained: dx = r_x / s
  PetscCall(VecCopy(rx, f->work_v_));
  PetscCall(VecScale(f->work_v_, 1.0 / f->shift_));
  PetscCall(conditions.CopyConstrained(f->work_v_, dx));
  // dv = s dx - r_x ; constrained: r_v / (s M)
  PetscCall(VecWAXPY(dv, -1.0, rx, dx));
  PetscCall(VecAXPY(dv, f->shift_ - 1.0, dx));
  PetscCall(VecPointwiseDivide(f->work_v_, rv, f->system_.LumpedMass()));
  PetscCall(VecScale(f->work_v_, 1.0 / f->shift_));
  PetscCall(conditions.CopyConstrained(f->work_v_, dv));
  PetscCall(f->Pack(dx, dv, correction));
  for (Vec *v : {&rx, &rv, &dx, &dv, &right_hand_side})
    PetscCall(VecDestroy(v));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode FirstOrderImplicitFormulation::SaveState(TS ts, IntegratorCheckpoint &checkpoint) {
  bool accessible = false;
  PetscInt length;
  PetscFunctionBeginUser;
  if (IsBdf(ts)) PetscCall(BdfStateAccessible(ts, &accessible));
  if (!accessible) PetscFunctionReturn(PETSC_SUCCESS);
  PetscCall(GetBdfHistoryLength(ts, &length));
  std::vector<Vec> history((size_t)length);
  for (Vec &v : history)
    PetscCall(VecDuplicate(state_, &v));
  PetscCall(GetBdfState(ts, checkpoint.scalars, history));
  while ((PetscInt)saved_.size() < 2 * length) {
    Vec v;
    PetscCall(VecDuplicate(velocity_, &v));
    saved_.push_back(v);
  }
  for (PetscInt i = 0; i < length; ++i) {
    PetscCall(Unpack(history[i], saved_[2 * i], saved_[2 * i + 1]));
    checkpoint.vectors.push_back({"bdf_history_" + std::to_string(i) + "_position", saved_[2 * i]});
    checkpoint.vectors.push_back({"bdf_history_" + std::to_string(i) + "_velocity", saved_[2 * i + 1]});
  }
  for (Vec &v : history)
    PetscCall(VecDestroy(&v));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode FirstOrderImplicitFormulation::RestoreState(TS ts, const RestartData &restart) {
  bool accessible = false;
  PetscFunctionBeginUser;
  if (IsBdf(ts)) PetscCall(BdfStateAccessible(ts, &accessible));
  if (!accessible) {
    PetscCall(PetscPrintf(
        system_.Lattice().Comm(),
        "mss: warning: cannot restore the integrator's state in this PETSc: the restart starts it "
        "afresh (not bitwise identical)\n"));
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  const std::vector<double> &scalars = restart.header->integrator_scalars;
  const PetscInt length = scalars.size() == 10 ? (PetscInt)scalars[1] : 0;
  std::vector<Vec> history((size_t)length);
  for (PetscInt i = 0; i < length; ++i) {
    const std::string name = "bdf_history_" + std::to_string(i);
    Vec x = restart.Vector(name + "_position"), v = restart.Vector(name + "_velocity");
    PetscCheck(x && v, system_.Lattice().Comm(), PETSC_ERR_USER_INPUT,
               "the checkpoint lacks the BDF history vector %s", name.c_str());
    PetscCall(VecDuplicate(state_, &history[i]));
    PetscCall(Pack(x, v, history[i]));
  }
  PetscCall(SetBdfState(ts, scalars, history));
  for (Vec &v : history)
    PetscCall(VecDestroy(&v));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace

std::unique_ptr<Formulation> CreateFirstOrderImplicitFormulation(MechanicalSystem &system,
                                                                 const Vec (&vectors)[3]) {
  return std::make_unique<FirstOrderImplicitFormulation>(system, vectors);
}

} // namespace mss
