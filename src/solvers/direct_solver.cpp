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

} // namespace mss
