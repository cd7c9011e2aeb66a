// Topology changes applied in place between steps. A removal closes the local cells' arrays up
// over the removed cells and drops the particles no cell uses any more; a separation puts its new
// particles in the distributed lattice's spare slots. The force model's batches, masses and
// reference positions and the boundary conditions change where the change reached, the
// formulation's state follows (new particles from their parents, dropped ones at rest), the
// tools' contact surface is found anew (friction histories kept per particle), and the run goes on
// with its vectors and TS. The work is proportional to the cells the change touched,
// plus passes over the local cells' arrays for a removal.
#include "simulation/simulation.hpp"

namespace mss {

namespace {

/// Whether the removal of `cells` leaves the most loaded rank with more than 10 % above the mean of
/// the cells left (the rebalance of Simulation::ChangeTopology). Collective.
PetscErrorCode RemovalUnbalances(const DistributedLattice &lattice, const std::vector<GlobalId> &cells,
                                 bool &unbalanced) {
  PetscFunctionBeginUser;
  GlobalId left = lattice.LocalCellCount(), most, total;
  for (GlobalId cell : cells)
    left -= lattice.LocalCell(cell) >= 0;
  PetscCallMPI(MPI_Allreduce(&left, &most, 1, MPI_INT64_T, MPI_MAX, lattice.Comm()));
  PetscCallMPI(MPI_Allreduce(&left, &total, 1, MPI_INT64_T, MPI_SUM, lattice.Comm()));
  PetscMPIInt size;
  PetscCallMPI(MPI_Comm_size(lattice.Comm(), &size));
  unbalanced = (double)most > (1 + rebalance_tolerance) * (double)total / size;
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace

PetscErrorCode Simulation::ChangeInPlace(TopologyChange &change, double time, const StateCarrier &carrier) {
  PetscFunctionBeginUser;
  if (!scene_.topology_in_place || !distributed_->HasSpareSlots()) PetscFunctionReturn(PETSC_SUCCESS);
  bool unbalanced = false; // (removals that make particles whose slots are used up: set up anew too)
  if (!change.removed_cells.empty())
    PetscCall(RemovalUnbalances(*distributed_, change.removed_cells, unbalanced));
  if (unbalanced) PetscFunctionReturn(PETSC_SUCCESS); // ChangeTopology partitions anew
  PetscCall(PetscLogStagePush(stages_.setup));
  const double start = MPI_Wtime();
  GlobalId removed = 0, cut = 0, torn = 0;
  std::vector<std::array<PetscInt, 2>> copies; // the new particles and their parents
  bool applied = true;
  if (!change.removed_cells.empty()) {
    Lattice::Removal removal;
    DistributedLattice::RemovalUpdate update;
    PetscCall(distributed_->ApplyRemoval(change.removed_cells, applied, removal, update));
    if (applied) {
      removed = lattice_.RemoveCells(change.removed_cells);
      PetscCall(system_->ApplyRemoval(update));
      PetscCall(carrier.removal(update));
      copies = update.copies;
      PetscCall(distributed_->CountCells());
      removed_in_place_ = true;
      change.removed_cells.clear();
    }
  }
  if (applied && !change.separated_faces.empty()) {
    Lattice::Separation separation;
    DistributedLattice::SeparationUpdate update;
    PetscCall(distributed_->ApplySeparation(change.separated_faces, applied, separation, update));
    if (applied) {
      lattice_.SeparateFaces(change.separated_faces);
      PetscCall(system_->ApplySeparation(update));
      PetscCall(carrier.separation(update));
      copies.insert(copies.end(), update.copies.begin(), update.copies.end());
      cut = change.cut_faces, torn = change.torn_faces;
      change.separated_faces.clear();
      change.cut_faces = change.torn_faces = 0;
    }
  }
  const bool any = removed > 0 || cut + torn > 0;
  if (any) PetscCall(system_->ChangeContactSurface(copies));
  if (any) topology_.ForgetTearCheck();
  if (any && frames_) PetscCall(frames_->ChangeMesh(*distributed_, system_->Model().ReferencePositions()));
  PetscCall(PetscLogStagePop());
  if (!any) PetscFunctionReturn(PETSC_SUCCESS); // nothing fitted: ChangeTopology applies it all
  const double seconds = MPI_Wtime() - start;
  TopologyCounts &counts = topology_.Counts();
  counts.events += change.Empty(); // else ChangeTopology counts the event
  ++counts.in_place;
  counts.removed_cells += removed;
  counts.cut_faces += cut;
  counts.torn_faces += torn;
  counts.in_place_seconds += seconds;
  PetscCall(RecordTopology(time, seconds, false, true));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
