// Default linear solver choice.
#include "simulation/linear_solver.hpp"

#include "solvers/cell_multigrid.hpp"
#include "solvers/direct_solver.hpp"

namespace mss {

PetscErrorCode SetDefaultLinearSolver(KSP ksp, Simulation &simulation, GlobalId direct_limit) {
  const Scene &scene = simulation.GetScene();
  LinearSolverKind kind = scene.linear_solver;
  PetscFunctionBeginUser;
  if (kind == LinearSolverKind::automatic) {
    if (simulation.Lattice().GlobalParticleCount() <= direct_limit)
      kind = LinearSolverKind::direct;
    else if (scene.material.poisson_ratio > cell_multigrid_poisson_ratio &&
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
