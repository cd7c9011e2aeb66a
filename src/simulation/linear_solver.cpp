// Default linear solver choice.
#include "simulation/linear_solver.hpp"

#include "solvers/cell_multigrid.hpp"
#include "solvers/direct_solver.hpp"

namespace mss {

namespace {

// Matrix products P^T A P (GAMG's coarse levels) on several ranks with PETSc's all-at-once
// algorithm, which adds the remote contributions to a row in a fixed order; the default adds them
// in message-arrival order, so that at three or more ranks the round-off, and hence the run,
// changed from one run to the next. A -matptap_via of the user's own is kept.
PetscErrorCode ReproducibleProducts(MPI_Comm comm) {
  PetscMPIInt size;
  PetscBool given;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  PetscCall(PetscOptionsHasName(nullptr, nullptr, "-matptap_via", &given));
  if (size > 1 && !given) PetscCall(PetscOptionsSetValue(nullptr, "-matptap_via", "allatonce"));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace

PetscErrorCode SetDefaultLinearSolver(KSP ksp, Simulation &simulation, GlobalId direct_limit) {
  const Scene &scene = simulation.GetScene();
  LinearSolverKind kind = scene.linear_solver;
  PetscFunctionBeginUser;
  PetscCall(ReproducibleProducts(simulation.Comm()));
  if (kind == LinearSolverKind::automatic) {
    if (simulation.Lattice().GlobalParticleCount() <= direct_limit)
      kind = LinearSolverKind::direct;
    else if (scene.material.poisson_ratio > cell_multigrid_poisson_ratio && !scene.ChangesTopology() &&
             CellMultigridCoarseCount(simulation.GlobalLattice()) <= cell_multigrid_coarse_limit)
      kind = LinearSolverKind::cell_multigrid;
    else
      kind = LinearSolverKind::gamg;
  }
  switch (kind) {
  case LinearSolverKind::direct:
    PetscCall(SetDirectSolver(ksp));
    simulation.MutableSummary().linear_solver = "direct";
    break;
  case LinearSolverKind::cell_multigrid:
    PetscCall(SetCellMultigrid(ksp, simulation.GlobalLattice(), simulation.Lattice(),
                               simulation.Conditions().ConstrainedRows()));
    simulation.MutableSummary().linear_solver = "cell_multigrid";
    break;
  case LinearSolverKind::gamg:
  case LinearSolverKind::automatic: { // automatic is resolved above
    PC pc;
    PetscCall(KSPSetType(ksp, KSPCG));
    PetscCall(KSPGetPC(ksp, &pc));
    PetscCall(PCSetType(pc, PCGAMG));
    PetscCall(KSPSetTolerances(ksp, 1e-8, PETSC_DEFAULT, PETSC_DEFAULT, 2000));
    simulation.MutableSummary().linear_solver = "gamg";
  }
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ChooseNewtonMatrix(Simulation &simulation, KSP ksp) {
  const JacobianKind kind = simulation.GetScene().jacobian;
  bool positive = kind == JacobianKind::positive, direct, lu;
  PetscFunctionBeginUser;
  PetscCall(IsDirectSolver(ksp, &direct, &lu));
  if (kind == JacobianKind::automatic) positive = !direct;
  simulation.System().SetSymmetricNewtonMatrix(!lu);
  simulation.Model().SetPositiveSemidefiniteHessian(positive);
  simulation.MutableSummary().jacobian = positive ? "positive" : "exact";
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
