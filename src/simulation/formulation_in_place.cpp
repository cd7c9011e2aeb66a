// A topology change applied in place, carried through a formulation's state by the same data a
// checkpoint holds of it: positions, velocities and the integrator's own vectors (TSALPHA2's
// acceleration and previous step, TSBDF's history, ...). Each new particle takes its parent's
// entries, a dropped particle zeros; the state goes back into the TS as a restart would put it,
// and the matrices are created anew for the changed pattern.
#include "simulation/formulation.hpp"

namespace mss {

PetscErrorCode Formulation::ApplySeparation(TS ts, const DistributedLattice::SeparationUpdate &update) {
  return CarryState(ts, update.copies, {});
}

PetscErrorCode Formulation::ApplyRemoval(TS ts, const DistributedLattice::RemovalUpdate &update) {
  return CarryState(ts, update.copies, update.dropped);
}

PetscErrorCode Formulation::CarryState(TS ts, const std::vector<std::array<PetscInt, 2>> &copies,
                                       const std::vector<PetscInt> &dropped) {
  PetscFunctionBeginUser;
  IntegratorCheckpoint integrator;
  PetscCall(TSGetTime(ts, &integrator.previous_time));
  PetscCall(SaveState(ts, integrator));
  std::map<std::string, Vec> vectors;
  for (const auto &entry : integrator.vectors) {
    PetscCall(CarryParticleEntries(entry.second, copies, dropped));
    vectors[entry.first] = entry.second;
  }
  PetscCall(CarryParticleEntries(positions_, copies, dropped));
  PetscCall(CarryParticleEntries(velocity_, copies, dropped));
  PetscCall(StoreState(ts));
  // the integrator's own state goes back before the next step, as a restart's does (TSPostStep
  // restarts a multistep method whose solution a post-step hook changed)
  carried_vectors_ = vectors;
  carried_header_ = CheckpointHeader{};
  carried_header_.previous_time = integrator.previous_time;
  carried_header_.integrator_scalars = integrator.scalars;
  carried_pending_ = !integrator.vectors.empty() || !integrator.scalars.empty();
  PetscCall(RebuildOperators(ts));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Formulation::RestoreCarriedState(TS ts) {
  PetscFunctionBeginUser;
  if (carried_pending_) PetscCall(RestoreState(ts, RestartData{&carried_header_, &carried_vectors_}));
  carried_pending_ = false;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Formulation::StoreState(TS ts) {
  Vec solution;
  PetscFunctionBeginUser;
  PetscCall(TSGetSolution(ts, &solution));
  PetscCall(Pack(positions_, velocity_, solution));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
