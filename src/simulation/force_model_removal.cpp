// Removals applied to the force model in place: the batches holding a removed cell or a cell next
// to one are skipped (their cells left move to batches of their own, as after a separation), every
// per-cell array closes up over the removed cells, and the particles the removed cells used get
// their masses summed anew from the cells left around them.
#include "simulation/force_model_classification.hpp"

#include <algorithm>
#include <iterator>

namespace mss {

namespace {

/// Keeps the entries of `values` (one per local cell) of the cells `map` keeps, in order.
template <typename T> void KeepMapped(std::vector<T> &values, const std::vector<PetscInt> &map) {
  size_t kept = 0;
  for (size_t c = 0; c < map.size() && c < values.size(); ++c)
    if (map[c] >= 0) values[kept++] = values[c];
  values.resize(kept);
}

/// The cells of `cells` (increasing) that `map` keeps, renumbered (still increasing).
std::vector<PetscInt> Renumbered(const std::vector<PetscInt> &cells, const std::vector<PetscInt> &map) {
  std::vector<PetscInt> kept;
  for (PetscInt c : cells)
    if (map[c] >= 0) kept.push_back(map[c]);
  return kept;
}

} // namespace

void ForceModel::CloseUpCells(const std::vector<PetscInt> &map) {
  // Batches holding a removed cell are skipped: their entries are not read again.
  auto renumber = [&](PetscInt &c) { c = c >= 0 ? map[c] : -1; };
  for (PetscInt &c : rows_.first)
    renumber(c);
  for (CellBatches *batches : {&interior_, &boundary_, &interface_}) {
    for (PetscInt &c : batches->rows)
      renumber(c);
    for (PetscInt &c : batches->cells)
      renumber(c);
  }
  KeepMapped(batch_of_cell_, map);
  KeepMapped(cell_materials_, map);
  base_non_interior_cells_ = Renumbered(base_non_interior_cells_, map);
  // the cells reached before, with their classification
  Classification &found = *reached_classification_;
  auto classification = std::make_unique<Classification>();
  std::vector<PetscInt> reached;
  for (size_t n = 0; n < reached_cells_.size(); ++n) {
    if (map[reached_cells_[n]] < 0) continue;
    reached.push_back(map[reached_cells_[n]]);
    const std::int32_t entry = found.entry[n];
    classification->cell_class.push_back(found.cell_class[n]);
    classification->key.push_back(found.key[n]);
    classification->entry.push_back(entry < 0 ? -1 : (std::int32_t)classification->springs.size());
    if (entry >= 0) classification->springs.push_back(found.springs[entry]);
  }
  reached_cells_.swap(reached);
  reached_classification_ = std::move(classification);
  non_interior_stale_ = true;
  classification_.reset();             // a set-up after this one classifies every cell
  assembly_rounds_ = AssemblyRounds{}; // computed again at the next assembly
}

PetscErrorCode ForceModel::ApplyRemoval(const DistributedLattice::RemovalUpdate &update) {
  PetscFunctionBeginUser;
  std::vector<PetscInt> out;
  std::set_union(update.removed.begin(), update.removed.end(), update.reached.begin(), update.reached.end(),
                 std::back_inserter(out));
  const std::vector<PetscInt> moved = TakeOutBatches(out);
  CloseUpCells(update.cell_map);
  ClassifyReached(Renumbered(moved, update.cell_map), Renumbered(update.reached, update.cell_map));
  PetscCall(SetSplitPointMasses(update.particles));
  PetscCall(SetRestPositions(update.particles)); // the particles made stand at their point
  Vec local;
  PetscScalar *mass;
  PetscCall(VecGhostGetLocalForm(mass_, &local));
  PetscCall(VecGetArray(local, &mass));
  for (PetscInt p : update.dropped)
    for (int d = 0; d < 3; ++d)
      mass[3 * p + d] = 0;
  PetscCall(VecRestoreArray(local, &mass));
  PetscCall(VecGhostRestoreLocalForm(mass_, &local));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
