// The formulation interface: state packing and the choice of formulation by TS type.
#include "simulation/formulation.hpp"

#include "simulation/formulations/verlet_ts.hpp"

#include <algorithm>

namespace mss {

Vec RestartData::Vector(const std::string &name) const {
  if (!vectors) return nullptr;
  auto found = vectors->find(name);
  return found == vectors->end() ? nullptr : found->second;
}

Formulation::Formulation(MechanicalSystem &system, const Vec (&vectors)[3])
    : system_(system), positions_(vectors[0]), velocity_(vectors[1]), forces_(vectors[2]) {
  for (Vec v : vectors)
    PetscObjectReference((PetscObject)v);
  coordinates_ = 3 * system.Lattice().OwnedCount();
}

Formulation::~Formulation() {
  VecDestroy(&positions_);
  VecDestroy(&velocity_);
  VecDestroy(&forces_);
}

PetscErrorCode Formulation::CarryOwnStates(TS ts, const std::vector<std::array<PetscInt, 2>> &copies,
                                           const std::vector<PetscInt> &dropped) {
  Vec state, x_local, v_local;
  PetscScalar *u;
  const PetscScalar *x, *v;
  PetscFunctionBeginUser;
  PetscCall(CarryParticleEntries(positions_, copies, dropped));
  PetscCall(CarryParticleEntries(velocity_, copies, dropped));
  // U = [x; v] at the particles changed (owned), not a pass over every particle
  PetscCall(TSGetSolution(ts, &state));
  PetscCall(VecGetArray(state, &u));
  PetscCall(VecGhostGetLocalForm(positions_, &x_local));
  PetscCall(VecGhostGetLocalForm(velocity_, &v_local));
  PetscCall(VecGetArrayRead(x_local, &x));
  PetscCall(VecGetArrayRead(v_local, &v));
  auto store = [&](PetscInt p) {
    for (int d = 0; d < 3 && 3 * p < coordinates_; ++d)
      u[3 * p + d] = x[3 * p + d], u[coordinates_ + 3 * p + d] = v[3 * p + d];
  };
  for (const auto &copy : copies)
    store(copy[0]);
  for (PetscInt p : dropped)
    store(p);
  PetscCall(VecRestoreArrayRead(v_local, &v));
  PetscCall(VecRestoreArrayRead(x_local, &x));
  PetscCall(VecGhostRestoreLocalForm(velocity_, &v_local));
  PetscCall(VecGhostRestoreLocalForm(positions_, &x_local));
  PetscCall(VecRestoreArray(state, &u));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Formulation::LoadState(TS ts) {
  Vec solution;
  PetscFunctionBeginUser;
  PetscCall(TSGetSolution(ts, &solution));
  PetscCall(Unpack(solution, positions_, velocity_));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Formulation::LinearSolver(TS, KSP *ksp) {
  PetscFunctionBeginUser;
  *ksp = nullptr;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Formulation::Pack(Vec positions, Vec velocity, Vec state) const {
  const PetscScalar *x, *v;
  PetscScalar *u;
  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(positions, &x));
  PetscCall(VecGetArrayRead(velocity, &v));
  PetscCall(VecGetArray(state, &u));
  std::copy(x, x + coordinates_, u);
  std::copy(v, v + coordinates_, u + coordinates_);
  PetscCall(VecRestoreArray(state, &u));
  PetscCall(VecRestoreArrayRead(velocity, &v));
  PetscCall(VecRestoreArrayRead(positions, &x));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Formulation::Unpack(Vec state, Vec positions, Vec velocity) const {
  const PetscScalar *u;
  PetscScalar *x, *v;
  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(state, &u));
  PetscCall(VecGetArray(positions, &x));
  PetscCall(VecGetArray(velocity, &v));
  std::copy(u, u + coordinates_, x);
  std::copy(u + coordinates_, u + 2 * coordinates_, v);
  PetscCall(VecRestoreArray(velocity, &v));
  PetscCall(VecRestoreArray(positions, &x));
  PetscCall(VecRestoreArrayRead(state, &u));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Formulation::CreatePackedState(Vec *state) const {
  PetscFunctionBeginUser;
  PetscCall(VecCreateMPI(system_.Lattice().Comm(), 2 * coordinates_, PETSC_DETERMINE, state));
  PetscCall(Pack(positions_, velocity_, *state));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode CreateFormulation(const std::string &type, MechanicalSystem &system, const Vec (&vectors)[3],
                                 std::unique_ptr<Formulation> &formulation) {
  PetscFunctionBeginUser;
  if (type == ts_type_verlet)
    formulation = CreateVerletFormulation(system, vectors);
  else if (type == ts_type_implicit_volume)
    formulation = CreateImplicitVolumeFormulation(system, vectors);
  else if (type == TSBASICSYMPLECTIC)
    formulation = CreateSplitVerletFormulation(system, vectors);
  else if (type == TSRK || type == TSEULER || type == TSSSP)
    formulation = CreateFirstOrderExplicitFormulation(system, vectors);
  else if (type == TSALPHA2)
    formulation = CreateGeneralizedAlphaFormulation(system, vectors);
  else
    formulation = CreateFirstOrderImplicitFormulation(system, vectors);
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
