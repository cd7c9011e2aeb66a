// MUMPS direct solves.
#include "solvers/direct_solver.hpp"

namespace mss {

PetscErrorCode SetDirectSolver(KSP ksp, bool symmetric, MatSolverType package) {
  PC pc;
  PetscMPIInt size;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_size(PetscObjectComm((PetscObject)ksp), &size));
  PetscCall(KSPGetPC(ksp, &pc));
  PetscCall(KSPSetType(ksp, KSPPREONLY));
  const PCType factorization = symmetric ? PCCHOLESKY : PCLU;
  if (size == 1) {
    PetscCall(PCSetType(pc, factorization));
    PetscCall(PCFactorSetMatSolverType(pc, package));
  } else {
    PetscCall(PCSetType(pc, PCREDUNDANT));
    PetscCall(PCRedundantSetNumber(pc, size));
    KSP inner;
    PC inner_pc;
    PetscCall(PCRedundantGetKSP(pc, &inner));
    PetscCall(KSPSetType(inner, KSPPREONLY));
    PetscCall(KSPGetPC(inner, &inner_pc));
    PetscCall(PCSetType(inner_pc, factorization));
    PetscCall(PCFactorSetMatSolverType(inner_pc, package));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SetDirectSolverFromOptions(KSP ksp) {
  PC pc;
  PetscBool redundant;
  PetscFunctionBeginUser;
  PetscCall(KSPSetFromOptions(ksp));
  PetscCall(KSPGetPC(ksp, &pc));
  PetscCall(PetscObjectTypeCompare((PetscObject)pc, PCREDUNDANT, &redundant));
  if (redundant) {
    KSP inner;
    PetscCall(PCRedundantGetKSP(pc, &inner));
    PetscCall(KSPSetFromOptions(inner));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

namespace {
// The PC that factors: ksp's own, or the inner one of PCREDUNDANT.
PetscErrorCode InnerPC(KSP ksp, PC *pc) {
  PetscBool redundant;
  PetscFunctionBeginUser;
  PetscCall(KSPGetPC(ksp, pc));
  PetscCall(PetscObjectTypeCompare((PetscObject)*pc, PCREDUNDANT, &redundant));
  if (redundant) {
    KSP inner;
    PetscCall(PCRedundantGetKSP(*pc, &inner));
    PetscCall(KSPGetPC(inner, pc));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}
} // namespace

PetscErrorCode IsDirectSolver(KSP ksp, bool *direct, bool *lu) {
  PC pc;
  PetscBool factor, is_lu;
  PetscFunctionBeginUser;
  PetscCall(InnerPC(ksp, &pc));
  PetscCall(PetscObjectTypeCompareAny((PetscObject)pc, &factor, PCLU, PCCHOLESKY, ""));
  PetscCall(PetscObjectTypeCompare((PetscObject)pc, PCLU, &is_lu));
  *direct = factor;
  if (lu) *lu = is_lu;
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
