// Separations (cuts, tears) applied in place between steps: the distributed lattice's spare slots
// take the new particles, the force model's batches, masses and reference positions and the
// boundary conditions change where the separation reached, the formulation's state is copied to
// the new particles from their parents, and the run goes on with its vectors and TS. The work is
// proportional to the cells the separation touched, not to the lattice.
#include "simulation/simulation.hpp"

namespace mss {

bool Simulation::SeparatesDuringRun() const {
  if (scene_.tear_strain > 0) return true;
  for (const ToolDescription &tool : scene_.tools)
    if (tool.cuts) return true;
  return false;
}

PetscErrorCode Simulation::SeparateInPlace(const TopologyChange &change, TS ts, Formulation &formulation,
                                           bool &applied) {
  PetscFunctionBeginUser;
  applied = false;
  if (!scene_.topology_in_place || !change.removed_cells.empty() || !distributed_->HasSpareSlots() ||
      !formulation.SeparatesInPlace() || system_->HasStiffnessDamping())
    PetscFunctionReturn(PETSC_SUCCESS);
  for (const ToolDescription &tool : scene_.tools) // a pushing tool's contact surface would change
    if (!tool.cuts) PetscFunctionReturn(PETSC_SUCCESS);
  PetscCall(PetscLogStagePush(stages_.setup));
  const double start = MPI_Wtime();
  Lattice::Separation separation;
  DistributedLattice::SeparationUpdate update;
  PetscCall(distributed_->ApplySeparation(change.separated_faces, applied, separation, update));
  if (applied) {
    lattice_.SeparateFaces(change.separated_faces);
    PetscCall(system_->ApplySeparation(update));
    PetscCall(formulation.ApplySeparation(ts, update));
    if (frames_) PetscCall(frames_->ChangeMesh(*distributed_, system_->Model().ReferencePositions()));
  }
  PetscCall(PetscLogStagePop());
  if (!applied) PetscFunctionReturn(PETSC_SUCCESS); // no spare slot left somewhere: ChangeTopology
  const double seconds = MPI_Wtime() - start;
  TopologyCounts &counts = topology_.Counts();
  ++counts.events, ++counts.in_place;
  counts.cut_faces += change.cut_faces;
  counts.torn_faces += change.torn_faces;
  counts.in_place_seconds += seconds;
  PetscReal time;
  PetscCall(TSGetTime(ts, &time));
  PetscCall(RecordTopology(time, seconds, false, true));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
