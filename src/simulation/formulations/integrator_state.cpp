// Mirrors of TS_Alpha (src/ts/impls/implicit/alpha/alpha2.c) and TS_BDF (src/ts/impls/bdf/bdf.c)
// of PETSc 3.18, validated before use.
#include "simulation/formulations/integrator_state.hpp"

#include <petsc/private/tsimpl.h>

#include <cmath>
#include <cstring>

namespace mss {

namespace {
struct Alpha2Mirror {
  PetscReal stage_time, shift_V, shift_A, scale_F;
  Vec X0, Xa, X1;
  Vec V0, Va, V1;
  Vec A0, Aa, A1;
  Vec vec_dot;
  PetscReal Alpha_m, Alpha_f, Gamma, Beta;
  PetscInt order;
  Vec vec_sol_prev, vec_dot_prev;
  Vec vec_lte_work[2];
  TSStepStatus status;
};

bool IsVector(Vec v) {
  return v && ((PetscObject)v)->classid == VEC_CLASSID;
}
struct BdfMirror {
  PetscInt k, n;
  PetscReal time[6 + 2];
  Vec work[6 + 2];
  Vec tvwork[6 + 2];
  PetscReal shift;
  Vec vec_dot, vec_wrk, vec_lte;
  PetscBool transientvar;
  PetscInt order;
  TSStepStatus status;
};
} // namespace

PetscErrorCode Alpha2StateAccessible(TS ts, bool *accessible) {
  PetscBool is_alpha2;
  PetscFunctionBeginUser;
  *accessible = false;
  PetscCall(PetscObjectTypeCompare((PetscObject)ts, TSALPHA2, &is_alpha2));
  if (!is_alpha2 || !ts->data) PetscFunctionReturn(PETSC_SUCCESS);
  const Alpha2Mirror *state = (const Alpha2Mirror *)ts->data;
  PetscReal alpha_m, alpha_f, gamma, beta;
  PetscCall(TSAlpha2GetParams(ts, &alpha_m, &alpha_f, &gamma, &beta));
  const Vec vectors[9] = {state->X0, state->Xa, state->X1, state->V0, state->Va,
                          state->V1, state->A0, state->Aa, state->A1};
  bool ok =
      state->Alpha_m == alpha_m && state->Alpha_f == alpha_f && state->Gamma == gamma && state->Beta == beta;
  for (int a = 0; a < 9 && ok; ++a) {
    ok = IsVector(vectors[a]);
    for (int b = 0; b < a && ok; ++b)
      ok = vectors[a] != vectors[b];
  }
  ok = ok && (!state->vec_sol_prev || IsVector(state->vec_sol_prev)) &&
       (!state->vec_dot_prev || IsVector(state->vec_dot_prev));
  *accessible = ok;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode GetAlpha2State(TS ts, Vec acceleration, Vec previous_positions, Vec previous_velocity,
                              PetscReal *previous_time) {
  PetscFunctionBeginUser;
  const Alpha2Mirror *state = (const Alpha2Mirror *)ts->data;
  PetscCall(VecCopy(state->A1, acceleration));
  PetscCall(VecCopy(state->X0, previous_positions));
  PetscCall(VecCopy(state->V0, previous_velocity));
  *previous_time = ts->ptime_prev;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SetAlpha2State(TS ts, Vec acceleration, Vec previous_positions, Vec previous_velocity,
                              PetscReal previous_time) {
  PetscFunctionBeginUser;
  Alpha2Mirror *state = (Alpha2Mirror *)ts->data;
  PetscCall(VecCopy(acceleration, state->A1));
  PetscCall(VecCopy(previous_positions, state->X0));
  PetscCall(VecCopy(previous_velocity, state->V0));
  ts->ptime_prev = previous_time;
  ts->steprestart = PETSC_FALSE;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode BdfStateAccessible(TS ts, bool *accessible) {
  PetscBool is_bdf;
  PetscFunctionBeginUser;
  *accessible = false;
  PetscCall(PetscObjectTypeCompare((PetscObject)ts, TSBDF, &is_bdf));
  if (!is_bdf || !ts->data) PetscFunctionReturn(PETSC_SUCCESS);
  const BdfMirror *state = (const BdfMirror *)ts->data;
  PetscInt order;
  PetscCall(TSBDFGetOrder(ts, &order));
  bool ok = state->order == order && state->n >= 0 && state->n <= 7 && state->k >= 0 && state->k <= order &&
            !state->transientvar && IsVector(state->vec_dot) && IsVector(state->vec_wrk) &&
            IsVector(state->vec_lte);
  for (int a = 0; a < 8 && ok; ++a) {
    ok = IsVector(state->work[a]) && state->tvwork[a] == nullptr;
    for (int b = 0; b < a && ok; ++b)
      ok = state->work[a] != state->work[b];
  }
  *accessible = ok;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode GetBdfHistoryLength(TS ts, PetscInt *length) {
  PetscFunctionBeginUser;
  *length = ((const BdfMirror *)ts->data)->n;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode GetBdfState(TS ts, std::vector<double> &scalars, const std::vector<Vec> &history) {
  PetscFunctionBeginUser;
  const BdfMirror *state = (const BdfMirror *)ts->data;
  scalars = {(double)state->k, (double)state->n};
  for (int i = 0; i < 8; ++i)
    scalars.push_back(state->time[i]);
  for (size_t i = 0; i < history.size(); ++i)
    PetscCall(VecCopy(state->work[i + 1], history[i]));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SetBdfState(TS ts, const std::vector<double> &scalars, const std::vector<Vec> &history) {
  PetscFunctionBeginUser;
  BdfMirror *state = (BdfMirror *)ts->data;
  PetscCheck(scalars.size() == 10 && (PetscInt)scalars[1] == (PetscInt)history.size(), PETSC_COMM_SELF,
             PETSC_ERR_USER_INPUT, "the checkpoint's BDF state is inconsistent");
  state->k = (PetscInt)scalars[0];
  state->n = (PetscInt)scalars[1];
  for (int i = 0; i < 8; ++i)
    state->time[i] = scalars[2 + i];
  for (size_t i = 0; i < history.size(); ++i)
    PetscCall(VecCopy(history[i], state->work[i + 1]));
  ts->steprestart = PETSC_FALSE;
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
