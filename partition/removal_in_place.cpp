// Removals applied in place: the removed cells leave the local cells' arrays, the particles no
// cell uses any more are dropped from their slots, and every vector keeps its layout.
#include "partition/distributed_lattice.hpp"

#include <algorithm>

namespace mss {

namespace {

/// Keeps the entries of `values` (`width` per local cell) of the cells `map` keeps, in order.
template <typename T> void CloseUp(std::vector<T> &values, const std::vector<PetscInt> &map, size_t width) {
  if (values.empty()) return;
  for (size_t c = 0; c < map.size(); ++c)
    if (map[c] >= 0 && (size_t)map[c] != c)
      std::copy_n(values.begin() + width * c, width, values.begin() + width * (size_t)map[c]);
  PetscInt kept = 0;
  for (PetscInt to : map)
    kept += to >= 0;
  values.resize(width * (size_t)kept);
}

} // namespace

PetscErrorCode DistributedLattice::ApplyRemoval(const std::vector<GlobalId> &cells, bool &applied,
                                                Lattice::Removal &removal, RemovalUpdate &update) {
  PetscFunctionBeginUser;
  removal = lattice_.RemoveCellsReporting(cells);
  update = RemovalUpdate{};
  applied = reserve_spare_slots_ && ParticlesFit(removal.made);
  if (!applied) PetscFunctionReturn(PETSC_SUCCESS);
  for (GlobalId id : removal.cells)
    if (const PetscInt c = LocalCell(id); c >= 0) update.removed.push_back(c);
  for (GlobalId id : removal.reached)
    if (const PetscInt c = LocalCell(id); c >= 0) update.reached.push_back(c);
  PetscCall(PlaceParticles(removal.made, update.copies));
  for (GlobalId id : removal.particles)
    if (const PetscInt p = LocalSlot(id); p >= 0) update.particles.push_back(p);
  std::sort(update.particles.begin(), update.particles.end());
  if (!removal.made.empty()) PetscCall(UpdateCorners(update.reached));
  // the cells' arrays closed up over the removed cells (in order: the lattice order stays)
  update.cell_map.resize(cell_ids_.size());
  PetscInt next = 0;
  size_t removed = 0;
  for (size_t c = 0; c < cell_ids_.size(); ++c) {
    const bool gone = removed < update.removed.size() && update.removed[removed] == (PetscInt)c;
    removed += gone;
    update.cell_map[c] = gone ? -1 : next++;
  }
  CloseUp(cell_ids_, update.cell_map, 1);
  CloseUp(cell_corners_, update.cell_map, 8);
  CloseUp(base_corners_, update.cell_map, 8);
  // the dropped particles keep their slots, free (a lattice point's entry keeps its order)
  for (GlobalId id : removal.dropped) {
    const PetscInt p = LocalSlot(id);
    if (p < 0) continue;
    update.dropped.push_back(p);
    if (id < lattice_.GridPointCount())
      particle_ids_[p] = DroppedEntry(id);
    else {
      particle_ids_[p] = -1;
      split_slot_.erase(id);
    }
  }
  std::sort(update.dropped.begin(), update.dropped.end());
  // a particle made with a lattice point's id keeps a particle that was there (its group gone)
  for (const auto &particle : removal.made)
    global_particle_count_ += particle[0] >= lattice_.GridPointCount();
  global_particle_count_ -= (GlobalId)removal.dropped.size();
  natural_stale_ = true;
  // the natural cell order is built anew at the next output
  PetscCall(VecScatterDestroy(&cell_to_natural_));
  PetscCall(VecScatterDestroy(&cell_block_to_natural_));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode DistributedLattice::CountCells() {
  PetscFunctionBeginUser;
  GlobalId local = (GlobalId)cell_ids_.size(), maximum, sum;
  PetscCallMPI(MPI_Allreduce(&local, &maximum, 1, MPI_INT64_T, MPI_MAX, comm_));
  PetscCallMPI(MPI_Allreduce(&local, &sum, 1, MPI_INT64_T, MPI_SUM, comm_));
  quality_.cells_max = maximum;
  quality_.cells_mean = double(sum) / size_;
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
