// Separations applied to the force model in place: the cells a separation reaches leave the
// batches of the hot loop (a batch holding one is skipped, its cells move) for batches of their
// own, built anew from those cells alone; the masses of the particles at the split points are
// summed from the cells around each point. What the model holds then depends only on the lattice
// without separations and on the set of cells separations reached, not on their order, so that a
// set-up on a lattice with separations (a restart) builds the same batches as the run did.
#include "simulation/force_model_classification.hpp"

#include <algorithm>

namespace mss {

namespace {

/// Where a cell sits: the structure (below) in the top bits, the batch's index in the others.
constexpr std::uint32_t structure_shift = 28, index_mask = (1u << structure_shift) - 1;
enum Structure : std::uint32_t {
  row_batch,
  class_row, ///< + class (interior, boundary, interface)
  gathered = class_row + 3,
  no_batch = gathered + 3 ///< in no batch (not expected: every cell is in one)
};

std::uint32_t Encode(std::uint32_t structure, size_t index) {
  return structure << structure_shift | (std::uint32_t)index;
}

/// Marks batch `index` of `flags` (sized to `count` on first use) skipped; false if it was.
bool Skip(std::vector<std::uint8_t> &flags, size_t count, size_t index) {
  if (flags.empty()) flags.assign(count, 0);
  if (flags[index]) return false;
  flags[index] = 1;
  return true;
}

} // namespace

void ForceModel::IndexBatches() {
  batch_of_cell_.assign(lattice_->LocalCellCount(), Encode(no_batch, 0));
  for (size_t r = 0; r < rows_.first.size(); ++r)
    for (int lane = cell_batch - rows_.count[r]; lane < cell_batch; ++lane)
      batch_of_cell_[rows_.first[r] + lane] = Encode(row_batch, r);
  const CellBatches *lists[3] = {&interior_, &boundary_, &interface_};
  for (std::uint32_t l = 0; l < 3; ++l) {
    const CellBatches &batches = *lists[l];
    for (size_t r = 0; r < batches.rows.size(); ++r)
      for (int lane = 0; lane < cell_batch; ++lane)
        batch_of_cell_[batches.rows[r] + lane] = Encode(class_row + l, r);
    for (size_t b = 0; b < batches.batch_starts.size(); ++b)
      for (size_t n = 0; n < batches.BatchSize(b); ++n)
        batch_of_cell_[batches.cells[batches.batch_starts[b] + n]] = Encode(gathered + l, b);
  }
}

void ForceModel::SeparateCells(const std::vector<PetscInt> &cells) {
  ClassifyReached(TakeOutBatches(cells), cells);
}

std::vector<PetscInt> ForceModel::TakeOutBatches(const std::vector<PetscInt> &cells) {
  std::vector<PetscInt> moved = cells; // the cells of every batch taken out, and `cells`
  auto take_row = [&](size_t r) {
    if (rows_.kind[r] == RowBatches::skipped) return;
    rows_.kind[r] = RowBatches::skipped;
    for (int lane = cell_batch - rows_.count[r]; lane < cell_batch; ++lane)
      moved.push_back(rows_.first[r] + lane);
  };
  CellBatches *lists[3] = {&interior_, &boundary_, &interface_};
  // a cell's batches are known from the batches' layout alone (batch_of_cell_ keeps them after
  // they are skipped): the same batches leave whatever the order of the separations
  for (PetscInt c : cells) {
    const std::uint32_t structure = batch_of_cell_[c] >> structure_shift;
    const size_t index = batch_of_cell_[c] & index_mask;
    if (structure == row_batch) {
      take_row(index);
      // the last batch of a run, shifted back, holds the cell in a lane it does not own
      const size_t next = index + 1;
      if (next < rows_.first.size() && rows_.first[next] <= c && c < rows_.first[next] + cell_batch)
        take_row(next);
    } else if (structure < gathered) {
      CellBatches &batches = *lists[structure - class_row];
      if (Skip(batches.row_skipped, batches.rows.size(), index))
        for (int lane = 0; lane < cell_batch; ++lane)
          moved.push_back(batches.rows[index] + lane);
    } else if (structure < no_batch) {
      CellBatches &batches = *lists[structure - gathered];
      if (Skip(batches.batch_skipped, batches.batch_starts.size(), index))
        for (size_t n = 0; n < batches.BatchSize(index); ++n)
          moved.push_back(batches.cells[batches.batch_starts[index] + n]);
    }
  }
  std::sort(moved.begin(), moved.end());
  moved.erase(std::unique(moved.begin(), moved.end()), moved.end());
  return moved;
}

void ForceModel::ClassifyReached(const std::vector<PetscInt> &moved, const std::vector<PetscInt> &changed) {
  // the separated cells: those before (their classification kept unless `changed` holds them) and
  // the moved ones, classified with the separations
  const Classification *before = reached_classification_.get();
  auto classification = std::make_unique<Classification>();
  std::vector<PetscInt> merged;
  std::set_union(reached_cells_.begin(), reached_cells_.end(), moved.begin(), moved.end(),
                 std::back_inserter(merged));
  const mss::Lattice &grid = lattice_->GetLattice();
  size_t old = 0;
  for (PetscInt c : merged) {
    while (old < reached_cells_.size() && reached_cells_[old] < c)
      ++old;
    const bool kept = old < reached_cells_.size() && reached_cells_[old] == c &&
                      !std::binary_search(changed.begin(), changed.end(), c);
    if (kept) {
      const std::int32_t entry = before->entry[old];
      classification->cell_class.push_back(before->cell_class[old]);
      classification->key.push_back(before->key[old]);
      classification->entry.push_back(entry < 0 ? -1 : (std::int32_t)classification->springs.size());
      if (entry >= 0) classification->springs.push_back(before->springs[entry]);
    } else {
      const GlobalId id = lattice_->CellIds()[c];
      ClassifyCell(grid.CellIndex(id), id, c, true, *classification);
    }
  }
  reached_cells_.swap(merged);
  reached_classification_ = std::move(classification);
  BuildSeparatedBatches();
}

void ForceModel::BuildSeparatedBatches() {
  const Classification &found = *reached_classification_;
  std::vector<ClassEntry> lists[3];
  for (size_t n = 0; n < reached_cells_.size(); ++n)
    lists[(int)found.cell_class[n]].push_back(
        {reached_cells_[n], found.key[n], (size_t)std::max(found.entry[n], 0)});
  for (auto *list : {&lists[1], &lists[2]}) // as ClassifyCells sorts its lists
    std::stable_sort(list->begin(), list->end(),
                     [](const ClassEntry &a, const ClassEntry &b) { return a.key < b.key; });
  const PetscInt *corners = lattice_->Corners().data();
  reached_interior_ = reached_boundary_ = reached_interface_ = CellBatches{};
  BuildBatches(lists[0], found.springs, corners, CellClass::interior, false, reached_interior_);
  BuildBatches(lists[1], found.springs, corners, CellClass::boundary, false, reached_boundary_);
  BuildBatches(lists[2], found.springs, corners, CellClass::interface, false, reached_interface_);
  non_interior_stale_ = true;
}

void ForceModel::ListNonInteriorCells() const {
  non_interior_stale_ = false;
  const Classification &found = *reached_classification_;
  std::vector<PetscInt> non_interior;
  for (PetscInt c : base_non_interior_cells_)
    if (!std::binary_search(reached_cells_.begin(), reached_cells_.end(), c)) non_interior.push_back(c);
  const size_t own = non_interior.size();
  for (size_t n = 0; n < reached_cells_.size(); ++n)
    if (found.cell_class[n] != CellClass::interior) non_interior.push_back(reached_cells_[n]);
  std::inplace_merge(non_interior.begin(), non_interior.begin() + own, non_interior.end());
  non_interior_cells_.swap(non_interior);
}

PetscErrorCode ForceModel::SetSplitPointMasses(const std::vector<PetscInt> &particles) {
  PetscFunctionBeginUser;
  const mss::Lattice &grid = lattice_->GetLattice();
  const std::vector<GlobalId> &ids = lattice_->ParticleIds();
  Vec local;
  PetscScalar *mass;
  PetscCall(VecGhostGetLocalForm(mass_, &local));
  PetscCall(VecGetArray(local, &mass));
  for (PetscInt p : particles) {
    if (ids[p] < 0) continue;
    const std::array<GlobalId, 3> point = grid.ParticleIndex(ids[p]);
    double sum = 0;
    for (int slot = 0; slot < corner_count; ++slot) { // the cells around the point, by id
      const GlobalId i = point[0] - 1 + (slot & 1), j = point[1] - 1 + ((slot >> 1) & 1),
                     k = point[2] - 1 + (slot >> 2);
      if (grid.CellExists(i, j, k) && grid.CornerParticle(i, j, k, corner_count - 1 - slot) == ids[p])
        sum += constants_[label_materials_[grid.Label(i, j, k)]].corner_mass;
    }
    for (int d = 0; d < 3; ++d)
      mass[3 * p + d] = sum;
  }
  PetscCall(VecRestoreArray(local, &mass));
  PetscCall(VecGhostRestoreLocalForm(mass_, &local));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ForceModel::ApplySeparation(const DistributedLattice::SeparationUpdate &update) {
  PetscFunctionBeginUser;
  if (!update.cells.empty()) SeparateCells(update.cells);
  assembly_rounds_ = AssemblyRounds{}; // the new particles' rounds: computed at the next assembly
  PetscCall(SetSplitPointMasses(update.particles));
  PetscCall(SetRestPositions(update.particles)); // the new particles stand at their point, at rest
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ForceModel::SetRestPositions(const std::vector<PetscInt> &particles) {
  PetscFunctionBeginUser;
  Vec local;
  PetscScalar *reference;
  PetscCall(VecGhostGetLocalForm(reference_, &local));
  PetscCall(VecGetArray(local, &reference));
  const mss::Lattice &grid = lattice_->GetLattice();
  for (PetscInt p : particles) {
    const std::array<GlobalId, 3> point = grid.ParticleIndex(lattice_->ParticleIds()[p]);
    const std::array<double, 3> x = grid.ParticlePosition(point[0], point[1], point[2]);
    for (int d = 0; d < 3; ++d)
      reference[3 * p + d] = x[d];
  }
  PetscCall(VecRestoreArray(local, &reference));
  PetscCall(VecGhostRestoreLocalForm(reference_, &local));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
