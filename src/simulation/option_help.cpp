// The solvers' options for -help.
#include "simulation/option_help.hpp"

#include "simulation/formulations/verlet_ts.hpp"
#include "solvers/cell_multigrid.hpp"

#include <petscts.h>

namespace mss {

PetscErrorCode PrintSolverOptionHelp(MPI_Comm comm) {
  TS ts;
  SNES snes;
  KSP schur;
  Mat stiffness;
  CellMultigridOptions multigrid;
  PetscFunctionBeginUser;
  PetscCall(RegisterVerletTS());
  PetscCall(TSCreate(comm, &ts)); // dynamic problems (TS, and the SNES of implicit methods)
  PetscCall(TSSetType(ts, ts_type_verlet));
  PetscCall(TSSetMaxTime(ts, 1.0)); // mss's default
  PetscCall(TSSetFromOptions(ts));
  PetscCall(TSDestroy(&ts));
  PetscCall(SNESCreate(comm, &snes)); // static problems and alpha2
  PetscCall(SNESSetFromOptions(snes));
  PetscCall(SNESDestroy(&snes));
  PetscCall(KSPCreate(comm, &schur)); // the velocity-eliminated system of first-order implicit methods
  PetscCall(KSPSetOptionsPrefix(schur, "schur_"));
  PetscCall(KSPSetFromOptions(schur));
  PetscCall(KSPDestroy(&schur));
  PetscCall(MatCreate(comm, &stiffness)); // the assembled stiffness
  PetscCall(MatSetOptionsPrefix(stiffness, "stiffness_"));
  PetscCall(MatSetFromOptions(stiffness));
  PetscCall(MatDestroy(&stiffness));
  PetscCall(ReadCellMultigridOptions(comm, multigrid));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
