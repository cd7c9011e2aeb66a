// The layout of the hot loop's batches (force_batch_layout.hpp).
#include "simulation/force_batch_layout.hpp"

#include <algorithm>

namespace mss {

namespace {

/// Reorders spring data of cells (element_spring_count values per cell, in batch order) into the
/// hot loop's layout: per batch (cells starts[b] .. starts[b + 1] - 1) element_spring_count springs
/// of cell_batch lanes each, zero in the lanes past the batch's cells. Empty data stays empty.
template <typename Value>
std::vector<Value> SpringMajor(const std::vector<Value> &per_cell, const std::vector<size_t> &starts) {
  if (per_cell.empty()) return {};
  std::vector<Value> lanes((size_t)element_spring_count * cell_batch * (starts.size() - 1), Value(0));
  for (size_t b = 0; b + 1 < starts.size(); ++b)
    for (size_t c = 0; c < starts[b + 1] - starts[b]; ++c)
      for (int s = 0; s < element_spring_count; ++s)
        lanes[((size_t)element_spring_count * b + s) * cell_batch + c] =
            per_cell[(size_t)element_spring_count * (starts[b] + c) + s];
  return lanes;
}

/// Whether each corner row of local cell c (corners a and a + 1 along i) is two consecutive particles.
bool RowShaped(const PetscInt *corners, PetscInt c) {
  for (int a = 0; a < corner_count; a += 2)
    if (corners[8 * c + a + 1] != corners[8 * c + a] + 1) return false;
  return true;
}

/// Whether local cell c + 1 follows cell c in a row batch: both row-shaped and each corner of c + 1
/// the particle after c's, so that the 9 particles of each corner row of a batch are consecutive.
bool ContinuesRow(const PetscInt *corners, PetscInt c) {
  for (int a = 0; a < corner_count; ++a)
    if (corners[8 * (c + 1) + a] != corners[8 * c + a] + 1) return false;
  return RowShaped(corners, c) && RowShaped(corners, c + 1);
}

} // namespace

unsigned PatternLowFaces(std::uint32_t pattern) {
  unsigned faces = 0;
  for (int s = 0; s < element_spring_count; ++s)
    if (pattern >> s & 1) faces |= LowAxes(element_springs[s]);
  return faces;
}

void BuildBatches(const std::vector<ClassEntry> &entries, const std::vector<OwnedSprings> &springs,
                  const PetscInt *corners, CellClass cell_class, bool with_rows, CellBatches &batches) {
  batches = CellBatches{};
  auto contiguous_row = [&](PetscInt first) {
    for (PetscInt c = first; c + 1 < first + cell_batch; ++c)
      if (!ContinuesRow(corners, c)) return false;
    return true;
  };
  auto append = [&](const ClassEntry &entry, bool row) {
    if (cell_class == CellClass::interior) return;
    const OwnedSprings &owned = springs[entry.data];
    if (cell_class == CellClass::boundary) {
      auto &target = row ? batches.row_multiplicity : batches.multiplicity;
      target.insert(target.end(), owned.multiplicity.begin(), owned.multiplicity.end());
    } else {
      auto &target = row ? batches.row_stiffness : batches.stiffness;
      target.insert(target.end(), owned.stiffness.begin(), owned.stiffness.end());
    }
  };
  std::vector<ClassEntry> rest;
  for (size_t n = 0; n < entries.size();) {
    const PetscInt first = entries[n].cell;
    bool row = with_rows && n + cell_batch <= entries.size() &&
               entries[n + cell_batch - 1].cell == first + cell_batch - 1 && contiguous_row(first);
    for (size_t m = 1; row && m < (size_t)cell_batch; ++m)
      row = entries[n + m].key == entries[n].key;
    if (!row) {
      rest.push_back(entries[n++]);
      continue;
    }
    batches.rows.push_back(first);
    batches.row_corners.insert(batches.row_corners.end(), corners + 8 * first, corners + 8 * first + 8);
    batches.row_materials.push_back((std::uint16_t)(entries[n].key >> 32));
    if (cell_class == CellClass::boundary)
      batches.row_low_faces.push_back((std::uint8_t)PatternLowFaces((std::uint32_t)entries[n].key));
    for (size_t m = n; m < n + cell_batch; ++m)
      append(entries[m], true);
    n += cell_batch;
  }
  std::stable_sort(rest.begin(), rest.end(),
                   [](const ClassEntry &a, const ClassEntry &b) { return (a.key >> 32) < (b.key >> 32); });
  for (size_t n = 0; n < rest.size(); ++n) {
    const std::uint16_t material = (std::uint16_t)(rest[n].key >> 32);
    if (batches.batch_starts.empty() || batches.batch_materials.back() != material ||
        batches.cells.size() - batches.batch_starts.back() == (size_t)cell_batch) {
      batches.batch_starts.push_back(batches.cells.size());
      batches.batch_materials.push_back(material);
      if (cell_class == CellClass::boundary) batches.low_faces.push_back(0);
    }
    if (cell_class == CellClass::boundary)
      batches.low_faces.back() |= (std::uint8_t)PatternLowFaces((std::uint32_t)rest[n].key);
    batches.cells.push_back(rest[n].cell);
    append(rest[n], false);
  }
  std::vector<size_t> row_starts(batches.rows.size() + 1), starts = batches.batch_starts;
  for (size_t r = 0; r < row_starts.size(); ++r)
    row_starts[r] = r * cell_batch;
  starts.push_back(batches.cells.size());
  batches.row_multiplicity = SpringMajor(batches.row_multiplicity, row_starts);
  batches.multiplicity = SpringMajor(batches.multiplicity, starts);
  batches.row_stiffness = SpringMajor(batches.row_stiffness, row_starts);
  batches.stiffness = SpringMajor(batches.stiffness, starts);
}

namespace {

/// Appends the row batches of the run of cells [start, end) (at least cell_batch of them) to rows.
void AppendRun(PetscInt start, PetscInt end, const std::vector<CellClass> &cell_class,
               const std::vector<std::uint64_t> &keys, const std::vector<std::int32_t> &entries,
               const std::vector<OwnedSprings> &springs, const std::vector<std::uint16_t> &materials,
               const PetscInt *corners, RowBatches &rows) {
  for (PetscInt own = start; own < end; own += cell_batch) {
    const PetscInt first = std::min<PetscInt>(own, end - cell_batch);
    const int count = (int)std::min<PetscInt>(cell_batch, end - own);
    bool interior = count == cell_batch;
    unsigned low_faces = 0;
    for (PetscInt c = first + cell_batch - count; c < first + cell_batch; ++c) {
      interior &= cell_class[c] == CellClass::interior;
      if (cell_class[c] != CellClass::interior) low_faces |= PatternLowFaces((std::uint32_t)keys[c]);
    }
    rows.first.push_back(first);
    rows.corners.insert(rows.corners.end(), corners + 8 * first, corners + 8 * first + 8);
    rows.count.push_back((std::uint8_t)count);
    rows.material.push_back(materials[first]);
    rows.kind.push_back(interior ? RowBatches::interior : (std::uint8_t)low_faces);
    if (interior) {
      rows.data.push_back(0);
      continue;
    }
    rows.data.push_back((std::uint32_t)(rows.multiplicity.size() / (element_spring_count * cell_batch)));
    const size_t block = rows.multiplicity.size();
    rows.multiplicity.resize(block + element_spring_count * cell_batch, 0);
    constexpr unsigned char sharing[3] = {4, 2, 1}; // an interior cell's multiplicity per spring kind
    for (int lane = cell_batch - count; lane < cell_batch; ++lane) {
      const PetscInt c = first + lane;
      for (int s = 0; s < element_spring_count; ++s)
        rows.multiplicity[block + cell_batch * s + lane] =
            cell_class[c] == CellClass::interior
                ? (OwnedByInteriorCell(element_springs[s]) ? sharing[(int)element_springs[s].kind] : 0)
                : springs[entries[c]].multiplicity[s];
    }
  }
}

} // namespace

void BuildRowBatches(const std::vector<CellClass> &cell_class, const std::vector<std::uint64_t> &keys,
                     const std::vector<std::int32_t> &entries, const std::vector<OwnedSprings> &springs,
                     const std::vector<std::uint16_t> &materials, const PetscInt *corners, RowBatches &rows,
                     std::vector<bool> &in_row) {
  rows = RowBatches{};
  const PetscInt count = (PetscInt)cell_class.size();
  in_row.assign(count, false);
  // interior and boundary cells; the first cell of a row (low face along i) too: the 4 springs of
  // its low face then run in all 8 lanes of the row's first batch, which costs less than a gathered
  // batch of its own
  auto joins = [&](PetscInt c) {
    return cell_class[c] == CellClass::interior || cell_class[c] == CellClass::boundary;
  };
  for (PetscInt start = 0; start < count;) {
    if (!joins(start)) {
      ++start;
      continue;
    }
    PetscInt end = start + 1;
    while (end < count && joins(end) && materials[end] == materials[end - 1] &&
           ContinuesRow(corners, end - 1))
      ++end;
    if (end - start >= cell_batch) {
      AppendRun(start, end, cell_class, keys, entries, springs, materials, corners, rows);
      std::fill(in_row.begin() + start, in_row.begin() + end, true);
    }
    start = end;
  }
}

void ScheduleForceZeroing(const PetscInt *corners, PetscInt local_count, RowBatches &rows) {
  std::vector<bool> touched(local_count, false);
  rows.zero_begin.assign(1, 0);
  rows.zero_ranges.clear(), rows.zero_first.clear();
  // particle p appended to the ranges from entry `from` on (extending the last one when it ends at p)
  auto append = [](std::vector<std::array<PetscInt, 2>> &ranges, size_t from, PetscInt p) {
    if (ranges.size() > from && ranges.back()[0] + ranges.back()[1] == p)
      ++ranges.back()[1];
    else
      ranges.push_back({p, 1});
  };
  for (size_t r = 0; r < rows.first.size(); ++r) {
    for (int row = 0; row < 4; ++row) { // corners 2 row and 2 row + 1: cell_batch + 1 particles
      const PetscInt start = corners[8 * rows.first[r] + 2 * row];
      for (PetscInt p = start; p <= start + 8; ++p)
        if (!touched[p]) touched[p] = true, append(rows.zero_ranges, rows.zero_begin.back(), p);
    }
    rows.zero_begin.push_back((std::uint32_t)rows.zero_ranges.size());
  }
  for (PetscInt p = 0; p < local_count; ++p)
    if (!touched[p]) append(rows.zero_first, 0, p);
}

} // namespace mss
