// Default linear solver choice.
#include "simulation/linear_solver.hpp"

namespace mss {

PetscErrorCode SetDefaultLinearSolver(KSP ksp, GlobalId particles, GlobalId limit) {
  PC pc;
  PetscMPIInt size;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_size(PetscObjectComm((PetscObject)ksp), &size));
  PetscCall(KSPGetPC(ksp, &pc));
  if (particles <= limit) {
    PetscCall(KSPSetType(ksp, KSPPREONLY));
    if (size == 1) {
      PetscCall(PCSetType(pc, PCLU));
      PetscCall(PCFactorSetMatSolverType(pc, MATSOLVERMUMPS));
    } else {
      PetscCall(PCSetType(pc, PCREDUNDANT));
      PetscCall(PCRedundantSetNumber(pc, size));
      KSP inner;
      PC inner_pc;
      PetscCall(PCRedundantGetKSP(pc, &inner));
      PetscCall(KSPSetType(inner, KSPPREONLY));
      PetscCall(KSPGetPC(inner, &inner_pc));
      PetscCall(PCSetType(inner_pc, PCLU));
      PetscCall(PCFactorSetMatSolverType(inner_pc, MATSOLVERMUMPS));
    }
  } else {
    PetscCall(KSPSetType(ksp, KSPCG));
    PetscCall(PCSetType(pc, PCGAMG));
    PetscCall(KSPSetTolerances(ksp, 1e-8, PETSC_DEFAULT, PETSC_DEFAULT, 2000));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode IsDirectSolver(KSP ksp, bool *direct) {
  PC pc;
  PetscBool redundant, factor;
  PetscFunctionBeginUser;
  PetscCall(KSPGetPC(ksp, &pc));
  PetscCall(PetscObjectTypeCompare((PetscObject)pc, PCREDUNDANT, &redundant));
  if (redundant) {
    KSP inner;
    PetscCall(PCRedundantGetKSP(pc, &inner));
    PetscCall(KSPGetPC(inner, &pc));
  }
  PetscCall(PetscObjectTypeCompareAny((PetscObject)pc, &factor, PCLU, PCCHOLESKY, ""));
  *direct = factor;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ChooseNewtonMatrix(Simulation &simulation, KSP ksp) {
  const JacobianKind kind = simulation.GetScene().jacobian;
  bool positive = kind == JacobianKind::positive;
  PetscFunctionBeginUser;
  if (kind == JacobianKind::automatic) {
    bool direct;
    PetscCall(IsDirectSolver(ksp, &direct));
    positive = !direct;
  }
  simulation.Model().SetPositiveSemidefiniteHessian(positive);
  simulation.MutableSummary().jacobian = positive ? "positive" : "exact";
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
