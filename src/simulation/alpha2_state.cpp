// Mirror of TS_Alpha (src/ts/impls/implicit/alpha/alpha2.c), validated before use.
#include "simulation/alpha2_state.hpp"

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

} // namespace mss
