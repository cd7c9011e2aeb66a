// The "verlet" TS type (see verlet_ts.hpp). It uses PETSc's implementation interface
// (petsc/private/tsimpl.h), the documented way to add a TS type with TSRegister.
#include "simulation/formulations/verlet_ts.hpp"

#include "common/petsc_compat.hpp"

#include <petsc/private/tsimpl.h>

namespace mss {

namespace {

struct VerletData {
  VerletStepFunction step = nullptr;
  void *context = nullptr;
};

PetscErrorCode TSStep_Verlet(TS ts) {
  VerletData *data = (VerletData *)ts->data;
  PetscFunctionBeginUser;
  PetscCheck(data->step, PetscObjectComm((PetscObject)ts), PETSC_ERR_ORDER,
             "TS verlet: no step function (VerletSetStepFunction)");
  PetscCall(TSPreStage(ts, ts->ptime));
  PetscCall(data->step(ts, ts->ptime, ts->time_step, ts->vec_sol, data->context));
  PetscCall(TSPostStage(ts, ts->ptime + ts->time_step, 0, &ts->vec_sol));
  ts->ptime += ts->time_step;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode TSSetUp_Verlet(TS ts) {
  PetscFunctionBeginUser;
  PetscCall(TSGetAdapt(ts, &ts->adapt));
  PetscCall(TSAdaptCandidatesClear(ts->adapt)); // fixed steps, as for basicsymplectic
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode TSDestroy_Verlet(TS ts) {
  PetscFunctionBeginUser;
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, "VerletSetStepFunction_C", nullptr));
  delete (VerletData *)ts->data;
  ts->data = nullptr;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode TSView_Verlet(TS ts, PetscViewer viewer) {
  PetscBool ascii, verlet;
  PetscFunctionBeginUser;
  PetscCall(PetscObjectTypeCompare((PetscObject)viewer, PETSCVIEWERASCII, &ascii));
  PetscCall(PetscObjectTypeCompare((PetscObject)ts, ts_type_verlet, &verlet));
  if (ascii)
    PetscCall(PetscViewerASCIIPrintf(viewer, verlet ? "  mss velocity Verlet (drift-kick-drift, fused)\n"
                                                    : "  mss leapfrog with the volume term implicit\n"));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SetStep_Verlet(TS ts, VerletStepFunction step, void *context) {
  VerletData *data = (VerletData *)ts->data;
  PetscFunctionBeginUser;
  data->step = step;
  data->context = context;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode TSCreate_Verlet(TS ts) {
  PetscFunctionBeginUser;
  ts->data = new VerletData;
  ts->ops->step = TSStep_Verlet;
  ts->ops->setup = TSSetUp_Verlet;
  ts->ops->destroy = TSDestroy_Verlet;
  ts->ops->view = TSView_Verlet;
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, "VerletSetStepFunction_C", SetStep_Verlet));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace

PetscErrorCode RegisterVerletTS() {
  static bool registered = false;
  PetscFunctionBeginUser;
  if (!registered) {
    PetscCall(TSRegister(ts_type_verlet, TSCreate_Verlet));
    PetscCall(TSRegister(ts_type_implicit_volume, TSCreate_Verlet));
  }
  registered = true;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode VerletSetStepFunction(TS ts, VerletStepFunction step, void *context) {
  PetscFunctionBeginUser;
  PetscUseMethod(ts, "VerletSetStepFunction_C", (TS, VerletStepFunction, void *), (ts, step, context));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
