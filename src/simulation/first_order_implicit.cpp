// First-order implicit methods (beuler, theta/Crank-Nicolson, bdf, ...) on U = [x; v]:
//   G_x = dx/dt - v                     (constrained: dx/dt - ramp rate)
//   G_v = M dv/dt + C v - F(x)          (constrained: M dv/dt)
// The Jacobian dG/dU + shift dG/dU' = [[s I, -I], [K, (s + a) M + b K0]] is applied matrix-free
// (a MATSHELL on the 6n unknowns) and preconditioned by eliminating dv exactly:
//   (K + s ((s + a) M + b K0)) dx = r_v + ((s + a) M + b K0) r_x,   dv = s dx - r_x,
// a particle-sized symmetric system solved by an inner KSP (prefix schur_; MUMPS or GAMG).
#include "simulation/dynamic_context.hpp"
#include "simulation/linear_solver.hpp"

namespace mss {

namespace {

struct ImplicitOperator {
  DynamicContext *context = nullptr;
  double shift = 0;
  Mat schur = nullptr; ///< K + s ((s + a) M + b K0), constrained rows and columns -> scale
  KSP inner = nullptr;
  Vec work_x = nullptr, work_v = nullptr, work_y = nullptr, work_z = nullptr;
};

ImplicitOperator implicit_operator; // one dynamic run at a time per process

// y = D v with D = (s + a) M + b K0.
PetscErrorCode ApplyDampedMass(ImplicitOperator &op, Vec v, Vec y) {
  const Scene &scene = op.context->simulation->GetScene();
  PetscFunctionBeginUser;
  PetscCall(VecPointwiseMult(y, op.context->simulation->Model().LumpedMass(), v));
  PetscCall(VecScale(y, op.shift + scene.damping_mass));
  if (op.context->reference_stiffness) {
    PetscCall(MatMult(op.context->reference_stiffness, v, op.work_z));
    PetscCall(VecAXPY(y, scene.damping_stiffness, op.work_z));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Split(ImplicitOperator &op, Vec state, Vec x, Vec v) {
  return UnpackState(*op.context, state, x, v);
}

PetscErrorCode JacobianMultiply(Mat jacobian, Vec input, Vec output) {
  ImplicitOperator *op;
  PetscFunctionBeginUser;
  PetscCall(MatShellGetContext(jacobian, &op));
  const BoundaryConditions &conditions = op->context->simulation->Conditions();
  Vec dx = op->work_x, dv = op->work_v, yx = op->work_y;
  PetscCall(Split(*op, input, dx, dv));
  // y_x = s dx - dv ; constrained: s dx
  PetscCall(VecWAXPY(yx, -1.0, dv, dx));
  PetscCall(VecAXPBY(yx, op->shift - 1.0, 1.0, dx)); // yx = s dx - dv
  Vec scaled;
  PetscCall(VecDuplicate(dx, &scaled));
  PetscCall(VecCopy(dx, scaled));
  PetscCall(VecScale(scaled, op->shift));
  PetscCall(conditions.CopyConstrained(scaled, yx));
  // y_v = K dx + D dv ; constrained: s M dv
  Vec yv;
  PetscCall(VecDuplicate(dx, &yv));
  PetscCall(MatMult(op->context->stiffness, dx, yv));
  PetscCall(ApplyDampedMass(*op, dv, scaled));
  PetscCall(VecAXPY(yv, 1.0, scaled));
  PetscCall(VecPointwiseMult(scaled, op->context->simulation->Model().LumpedMass(), dv));
  PetscCall(VecScale(scaled, op->shift));
  PetscCall(conditions.CopyConstrained(scaled, yv));
  PetscCall(PackState(*op->context, yx, yv, output));
  PetscCall(VecDestroy(&scaled));
  PetscCall(VecDestroy(&yv));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SchurPreconditioner(PC pc, Vec residual, Vec correction) {
  ImplicitOperator *op;
  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &op));
  const BoundaryConditions &conditions = op->context->simulation->Conditions();
  Vec rx, rv, dx, dv;
  PetscCall(VecDuplicate(op->work_x, &rx));
  PetscCall(VecDuplicate(op->work_x, &rv));
  PetscCall(VecDuplicate(op->work_x, &dx));
  PetscCall(VecDuplicate(op->work_x, &dv));
  PetscCall(Split(*op, residual, rx, rv));
  // right-hand side r_v + D r_x on free rows, 0 on constrained rows
  Vec right_hand_side;
  PetscCall(VecDuplicate(rx, &right_hand_side));
  PetscCall(VecCopy(rx, op->work_v));
  PetscCall(conditions.SetConstrained(op->work_v, 0.0));
  PetscCall(ApplyDampedMass(*op, op->work_v, right_hand_side));
  PetscCall(VecAXPY(right_hand_side, 1.0, rv));
  PetscCall(conditions.SetConstrained(right_hand_side, 0.0));
  PetscCall(KSPSolve(op->inner, right_hand_side, dx));
  // constrained: dx = r_x / s
  PetscCall(VecCopy(rx, op->work_v));
  PetscCall(VecScale(op->work_v, 1.0 / op->shift));
  PetscCall(conditions.CopyConstrained(op->work_v, dx));
  // dv = s dx - r_x ; constrained: r_v / (s M)
  PetscCall(VecWAXPY(dv, -1.0, rx, dx));
  PetscCall(VecAXPY(dv, op->shift - 1.0, dx));
  PetscCall(VecPointwiseDivide(op->work_v, rv, op->context->simulation->Model().LumpedMass()));
  PetscCall(VecScale(op->work_v, 1.0 / op->shift));
  PetscCall(conditions.CopyConstrained(op->work_v, dv));
  PetscCall(PackState(*op->context, dx, dv, correction));
  PetscCall(VecDestroy(&right_hand_side));
  PetscCall(VecDestroy(&rx));
  PetscCall(VecDestroy(&rv));
  PetscCall(VecDestroy(&dx));
  PetscCall(VecDestroy(&dv));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ImplicitResidual(TS, PetscReal time, Vec state, Vec state_rate, Vec residual, void *context) {
  DynamicContext &c = *(DynamicContext *)context;
  Simulation &s = *c.simulation;
  ImplicitOperator &op = implicit_operator;
  PetscFunctionBeginUser;
  PetscCall(UnpackState(c, state, c.positions, c.velocity));
  Vec rate_x = op.work_x, rate_v = op.work_v, gx = op.work_y;
  PetscCall(UnpackState(c, state_rate, rate_x, rate_v));
  // G_x = dx/dt - v (constrained: dx/dt - ramp rate)
  PetscCall(s.Conditions().SetVelocities(c.velocity, time));
  PetscCall(VecWAXPY(gx, -1.0, c.velocity, rate_x));
  PetscCall(UnpackState(c, state, c.positions, c.velocity)); // restore v
  // G_v = M dv/dt + C v - F(x) (constrained: M dv/dt)
  PetscCall(s.Model().ComputeForces(c.positions, s.Forces(), nullptr));
  PetscCall(AddDampingForces(c, c.velocity, s.Forces()));
  Vec gv;
  PetscCall(VecDuplicate(gx, &gv));
  PetscCall(VecPointwiseMult(gv, s.Model().LumpedMass(), rate_v));
  Vec inertia;
  PetscCall(VecDuplicate(gv, &inertia));
  PetscCall(VecCopy(gv, inertia));
  PetscCall(VecAXPY(gv, -1.0, s.Forces()));
  PetscCall(s.Conditions().CopyConstrained(inertia, gv));
  PetscCall(PackState(c, gx, gv, residual));
  PetscCall(VecDestroy(&gv));
  PetscCall(VecDestroy(&inertia));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ImplicitJacobian(TS, PetscReal, Vec state, Vec, PetscReal shift, Mat jacobian, Mat,
                                void *context) {
  DynamicContext &c = *(DynamicContext *)context;
  Simulation &s = *c.simulation;
  const Scene &scene = s.GetScene();
  ImplicitOperator &op = implicit_operator;
  PetscFunctionBeginUser;
  op.shift = shift;
  PetscCall(UnpackState(c, state, c.positions, c.velocity));
  PetscCall(s.Model().AssembleStiffness(c.positions, c.stiffness));
  // schur = K + s ((s + a) M + b K0)
  PetscCall(MatCopy(c.stiffness, op.schur, SAME_NONZERO_PATTERN));
  if (c.reference_stiffness)
    PetscCall(
        MatAXPY(op.schur, shift * scene.damping_stiffness, c.reference_stiffness, SAME_NONZERO_PATTERN));
  Vec diagonal;
  PetscCall(VecDuplicate(c.velocity, &diagonal));
  PetscCall(VecCopy(s.Model().LumpedMass(), diagonal));
  PetscCall(VecScale(diagonal, shift * (shift + scene.damping_mass)));
  PetscCall(MatDiagonalSet(op.schur, diagonal, ADD_VALUES));
  PetscCall(VecDestroy(&diagonal));
  const std::vector<PetscInt> &rows = s.Conditions().ConstrainedRows();
  PetscCall(
      MatZeroRowsColumns(op.schur, (PetscInt)rows.size(), rows.data(), c.constraint_scale, nullptr, nullptr));
  PetscCall(KSPSetOperators(op.inner, op.schur, op.schur));
  PetscCall(MatAssemblyBegin(jacobian, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(jacobian, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace

PetscErrorCode SetupFirstOrderImplicit(DynamicContext &c, TS ts, Vec state) {
  Simulation &s = *c.simulation;
  ImplicitOperator &op = implicit_operator;
  PetscFunctionBeginUser;
  op = ImplicitOperator();
  op.context = &c;
  PetscCall(s.Model().CreateStiffnessMatrix(&c.stiffness));
  PetscCall(s.Model().CreateStiffnessMatrix(&op.schur));
  PetscCall(VecDuplicate(c.velocity, &op.work_x));
  PetscCall(VecDuplicate(c.velocity, &op.work_v));
  PetscCall(VecDuplicate(c.velocity, &op.work_y));
  PetscCall(VecDuplicate(c.velocity, &op.work_z));
  Mat jacobian;
  PetscInt local;
  PetscCall(VecGetLocalSize(state, &local));
  PetscCall(MatCreateShell(s.Comm(), local, local, PETSC_DETERMINE, PETSC_DETERMINE, &op, &jacobian));
  PetscCall(MatShellSetOperation(jacobian, MATOP_MULT, (void (*)(void))JacobianMultiply));
  Vec residual;
  PetscCall(VecDuplicate(state, &residual));
  PetscCall(TSSetIFunction(ts, residual, ImplicitResidual, &c));
  PetscCall(TSSetIJacobian(ts, jacobian, jacobian, ImplicitJacobian, &c));
  PetscCall(VecDestroy(&residual));
  PetscCall(MatDestroy(&jacobian));
  SNES snes;
  KSP ksp;
  PC pc;
  PetscCall(TSGetSNES(ts, &snes));
  PetscCall(SNESGetKSP(snes, &ksp));
  PetscCall(KSPSetType(ksp, KSPGMRES));
  PetscCall(KSPSetTolerances(ksp, 1e-10, PETSC_DEFAULT, PETSC_DEFAULT, 100));
  PetscCall(KSPGetPC(ksp, &pc));
  PetscCall(PCSetType(pc, PCSHELL));
  PetscCall(PCShellSetContext(pc, &op));
  PetscCall(PCShellSetApply(pc, SchurPreconditioner));
  PetscCall(PCShellSetName(pc, "mss Schur elimination of the velocity"));
  PetscCall(KSPCreate(s.Comm(), &op.inner));
  PetscCall(KSPSetOptionsPrefix(op.inner, "schur_"));
  PetscCall(SetDefaultLinearSolver(op.inner, s, direct_solver_particle_limit_dynamic));
  PetscCall(KSPSetFromOptions(op.inner));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode FirstOrderImplicitLinearSolver(const DynamicContext &c, KSP *ksp) {
  PetscFunctionBeginUser;
  PetscCheck(implicit_operator.context == &c, PETSC_COMM_SELF, PETSC_ERR_ORDER,
             "the first-order implicit operator is not set up");
  *ksp = implicit_operator.inner;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode DestroyFirstOrderImplicit(DynamicContext &c) {
  ImplicitOperator &op = implicit_operator;
  PetscFunctionBeginUser;
  if (op.context != &c) PetscFunctionReturn(PETSC_SUCCESS);
  PetscCall(KSPDestroy(&op.inner));
  PetscCall(MatDestroy(&op.schur));
  PetscCall(VecDestroy(&op.work_x));
  PetscCall(VecDestroy(&op.work_v));
  PetscCall(VecDestroy(&op.work_y));
  PetscCall(VecDestroy(&op.work_z));
  op = ImplicitOperator();
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
