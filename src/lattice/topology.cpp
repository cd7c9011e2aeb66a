// Topology changes of the lattice: removed cells, separated faces, and the particles of the
// lattice points they split.
#include "lattice/lattice.hpp"

#include <algorithm>
#include <iterator>

namespace mss {

namespace {

/// The lattice points at the 4 corners of a face.
void AddFacePoints(const Lattice &lattice, GlobalId face, std::vector<GlobalId> &points) {
  const int axis = (int)(face % 3);
  const std::array<GlobalId, 3> cell = lattice.CellIndex(face / 3);
  const int u = (axis + 1) % 3, v = (axis + 2) % 3;
  for (int corner = 0; corner < 4; ++corner) {
    std::array<GlobalId, 3> point = cell;
    point[axis] += 1;
    point[u] += corner & 1;
    point[v] += corner >> 1;
    points.push_back(lattice.ParticleId(point[0], point[1], point[2]));
  }
}

GlobalId Root(std::array<int, 8> &parent, int slot) {
  while (parent[slot] != slot)
    slot = parent[slot] = parent[parent[slot]];
  return slot;
}

} // namespace

bool Lattice::FaceSeparated(GlobalId face) const {
  return std::binary_search(separated_faces_.begin(), separated_faces_.end(), face);
}

bool Lattice::IsSplitPoint(GlobalId i, GlobalId j, GlobalId k) const {
  return IsSplitPoint(ParticleId(i, j, k));
}

GlobalId Lattice::RemoveCells(const std::vector<GlobalId> &cells) {
  if (mask_.empty()) mask_.assign(BoxCellCount(), 1);
  std::vector<GlobalId> removed, points;
  for (GlobalId cell : cells) {
    if (cell < 0 || cell >= BoxCellCount() || mask_[cell] == 0) continue;
    const CellLabel label = labels_.empty() ? CellLabel(1) : labels_[cell];
    const auto entry = std::lower_bound(labels_present_.begin(), labels_present_.end(), label);
    --label_cell_counts_[entry - labels_present_.begin()];
    mask_[cell] = 0;
    if (!labels_.empty()) labels_[cell] = 0;
    --existing_cells_;
    removed.push_back(cell);
    if (split_points_.empty()) continue; // no split point whose groups could change
    const std::array<GlobalId, 3> index = CellIndex(cell);
    for (int corner = 0; corner < 8; ++corner)
      points.push_back(
          ParticleId(index[0] + (corner & 1), index[1] + ((corner >> 1) & 1), index[2] + (corner >> 2)));
  }
  std::sort(removed.begin(), removed.end());
  std::vector<GlobalId> merged;
  std::merge(removed_cells_.begin(), removed_cells_.end(), removed.begin(), removed.end(),
             std::back_inserter(merged));
  removed_cells_.swap(merged);
  // separated faces of a removed cell no longer separate two cells
  if (!separated_faces_.empty())
    separated_faces_.erase(std::remove_if(separated_faces_.begin(), separated_faces_.end(),
                                          [&](GlobalId face) {
                                            const auto low = CellIndex(face / 3);
                                            std::array<GlobalId, 3> high = low;
                                            ++high[face % 3];
                                            return !CellExists(low[0], low[1], low[2]) ||
                                                   !CellExists(high[0], high[1], high[2]);
                                          }),
                           separated_faces_.end());
  points.erase(std::remove_if(points.begin(), points.end(),
                              [&](GlobalId point) { return split_points_.count(point) == 0; }),
               points.end());
  UpdateSplitPoints(points);
  return (GlobalId)removed.size();
}

Lattice::Removal Lattice::RemoveCellsReporting(const std::vector<GlobalId> &cells) {
  Removal removal;
  for (GlobalId cell : cells)
    if (cell >= 0 && cell < BoxCellCount() && CellExists(cell)) removal.cells.push_back(cell);
  std::sort(removal.cells.begin(), removal.cells.end());
  removal.cells.erase(std::unique(removal.cells.begin(), removal.cells.end()), removal.cells.end());
  std::vector<GlobalId> points;
  for (GlobalId cell : removal.cells) {
    const std::array<GlobalId, 3> c = CellIndex(cell);
    for (int corner = 0; corner < 8; ++corner)
      points.push_back(ParticleId(c[0] + (corner & 1), c[1] + ((corner >> 1) & 1), c[2] + (corner >> 2)));
  }
  std::sort(points.begin(), points.end());
  points.erase(std::unique(points.begin(), points.end()), points.end());
  // the particle of each cell around each point (-1: no cell), before and after
  auto around = [&](GlobalId point) {
    const std::array<GlobalId, 3> p = ParticleIndex(point);
    std::array<GlobalId, 8> particle;
    for (int slot = 0; slot < 8; ++slot) {
      const GlobalId i = p[0] - 1 + (slot & 1), j = p[1] - 1 + ((slot >> 1) & 1), k = p[2] - 1 + (slot >> 2);
      particle[slot] = CellExists(i, j, k) ? CornerParticle(i, j, k, 7 - slot) : -1;
    }
    return particle;
  };
  std::vector<std::array<GlobalId, 8>> before(points.size());
  for (size_t n = 0; n < points.size(); ++n)
    before[n] = around(points[n]);
  RemoveCells(removal.cells);
  for (size_t n = 0; n < points.size(); ++n) {
    const std::array<GlobalId, 8> after = around(points[n]);
    for (int slot = 0; slot < 8; ++slot) {
      if (after[slot] < 0) continue;
      if (after[slot] != before[n][slot]) removal.made.push_back({after[slot], before[n][slot]});
      removal.particles.push_back(after[slot]);
    }
    for (int slot = 0; slot < 8; ++slot)
      if (before[n][slot] >= 0 && std::find(after.begin(), after.end(), before[n][slot]) == after.end())
        removal.dropped.push_back(before[n][slot]);
  }
  for (std::vector<GlobalId> *list : {&removal.particles, &removal.dropped}) {
    std::sort(list->begin(), list->end());
    list->erase(std::unique(list->begin(), list->end()), list->end());
  }
  // a group's cells all had one particle and all get the same new one: one parent per new id
  std::sort(removal.made.begin(), removal.made.end());
  removal.made.erase(std::unique(removal.made.begin(), removal.made.end(),
                                 [](const auto &a, const auto &b) { return a[0] == b[0]; }),
                     removal.made.end());
  for (GlobalId cell : removal.cells) {
    const std::array<GlobalId, 3> c = CellIndex(cell);
    for (GlobalId k = c[2] - 1; k <= c[2] + 1; ++k)
      for (GlobalId j = c[1] - 1; j <= c[1] + 1; ++j)
        for (GlobalId i = c[0] - 1; i <= c[0] + 1; ++i)
          if (CellExists(i, j, k)) removal.reached.push_back(CellId(i, j, k));
  }
  std::sort(removal.reached.begin(), removal.reached.end());
  removal.reached.erase(std::unique(removal.reached.begin(), removal.reached.end()), removal.reached.end());
  return removal;
}

std::vector<GlobalId> Lattice::NewSeparations(const std::vector<GlobalId> &faces) const {
  std::vector<GlobalId> added;
  for (GlobalId face : faces) {
    if (face < 0 || face >= 3 * BoxCellCount()) continue;
    const auto low = CellIndex(face / 3);
    std::array<GlobalId, 3> high = low;
    ++high[face % 3];
    if (!CellExists(low[0], low[1], low[2]) || !CellExists(high[0], high[1], high[2])) continue;
    if (FaceSeparated(face)) continue;
    added.push_back(face);
  }
  std::sort(added.begin(), added.end());
  added.erase(std::unique(added.begin(), added.end()), added.end());
  return added;
}

GlobalId Lattice::SeparateFaces(const std::vector<GlobalId> &faces) {
  return (GlobalId)SeparateFacesReporting(faces).faces.size();
}

Lattice::Separation Lattice::SeparateFacesReporting(const std::vector<GlobalId> &faces) {
  Separation separation;
  separation.faces = NewSeparations(faces);
  std::vector<GlobalId> merged, points;
  std::merge(separated_faces_.begin(), separated_faces_.end(), separation.faces.begin(),
             separation.faces.end(), std::back_inserter(merged));
  separated_faces_.swap(merged);
  for (GlobalId face : separation.faces)
    AddFacePoints(*this, face, points);
  std::sort(points.begin(), points.end());
  points.erase(std::unique(points.begin(), points.end()), points.end());
  // the particle of each cell around each point, before and after
  std::vector<std::array<GlobalId, 8>> before(points.size());
  for (size_t n = 0; n < points.size(); ++n) {
    const auto found = split_points_.find(points[n]);
    if (found != split_points_.end())
      before[n] = found->second;
    else
      before[n].fill(points[n]);
  }
  UpdateSplitPoints(points);
  for (size_t n = 0; n < points.size(); ++n) {
    const std::array<GlobalId, 3> p = ParticleIndex(points[n]);
    const auto found = split_points_.find(points[n]);
    for (int slot = 0; slot < 8; ++slot) {
      const GlobalId i = p[0] - 1 + (slot & 1), j = p[1] - 1 + ((slot >> 1) & 1), k = p[2] - 1 + (slot >> 2);
      if (!CellExists(i, j, k)) continue;
      separation.cells.push_back(CellId(i, j, k));
      const GlobalId after = found != split_points_.end() ? found->second[slot] : points[n];
      if (after != before[n][slot]) separation.particles.push_back({after, before[n][slot]});
    }
  }
  std::vector<GlobalId> &cells = separation.cells;
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  std::sort(separation.particles.begin(), separation.particles.end());
  separation.particles.erase(std::unique(separation.particles.begin(), separation.particles.end()),
                             separation.particles.end());
  return separation;
}

// Groups the cells around each point by the faces through it that are not separated (a point
// without a separated face keeps one particle for all its cells, as before any change).
void Lattice::UpdateSplitPoints(const std::vector<GlobalId> &points) {
  if (split_flags_.empty() && !points.empty()) split_flags_.assign(GridPointCount(), false);
  for (GlobalId point : points) {
    const std::array<GlobalId, 3> p = ParticleIndex(point);
    std::array<GlobalId, 8> cell;
    std::array<int, 8> parent;
    bool separated = false;
    for (int slot = 0; slot < 8; ++slot) {
      const GlobalId i = p[0] - 1 + (slot & 1), j = p[1] - 1 + ((slot >> 1) & 1), k = p[2] - 1 + (slot >> 2);
      cell[slot] = CellExists(i, j, k) ? CellId(i, j, k) : -1;
      parent[slot] = slot;
    }
    for (int slot = 0; slot < 8; ++slot)
      for (int axis = 0; axis < 3; ++axis) {
        const int other = slot | (1 << axis);
        if (other == slot || cell[slot] < 0 || cell[other] < 0) continue;
        if (FaceSeparated(FaceId(cell[slot], axis))) {
          separated = true;
          continue;
        }
        const GlobalId a = Root(parent, slot), b = Root(parent, other);
        if (a != b) parent[std::max(a, b)] = (int)std::min(a, b);
      }
    if (!separated) {
      split_points_.erase(point);
      split_flags_[point] = false;
      continue;
    }
    // each group's particle: the point's id for the group of its lowest cell, else from the
    // group's lowest cell and the point's corner in it (slots increase with cell id)
    std::array<GlobalId, 8> particle;
    particle.fill(-1);
    bool first = true;
    for (int slot = 0; slot < 8; ++slot) {
      if (cell[slot] < 0) continue;
      const int root = (int)Root(parent, slot);
      if (particle[root] < 0) {
        particle[root] = first ? point : GridPointCount() + 8 * cell[slot] + (7 - slot);
        first = false;
      }
      particle[slot] = particle[root];
    }
    split_points_[point] = particle;
    split_flags_[point] = true;
  }
}

std::vector<bool> Lattice::CellsNearChange(const std::vector<GlobalId> &cells,
                                           const std::vector<GlobalId> &faces) const {
  std::vector<bool> near(BoxCellCount(), false);
  // the cells (i, j, k) + (0..extent - 1) - 1 along each axis, those inside the box
  auto mark = [&](const std::array<GlobalId, 3> &first, const std::array<GlobalId, 3> &extent) {
    for (GlobalId k = std::max<GlobalId>(first[2], 0); k < std::min(first[2] + extent[2], cells_[2]); ++k)
      for (GlobalId j = std::max<GlobalId>(first[1], 0); j < std::min(first[1] + extent[1], cells_[1]); ++j)
        for (GlobalId i = std::max<GlobalId>(first[0], 0); i < std::min(first[0] + extent[0], cells_[0]); ++i)
          near[CellId(i, j, k)] = true;
  };
  for (GlobalId cell : cells) {
    if (cell < 0 || cell >= BoxCellCount()) continue;
    const std::array<GlobalId, 3> c = CellIndex(cell);
    mark({c[0] - 1, c[1] - 1, c[2] - 1}, {3, 3, 3});
  }
  for (GlobalId face : faces) { // the cells around its 4 corners: 3 x 3 across it, 2 along its axis
    if (face < 0 || face >= 3 * BoxCellCount()) continue;
    const int axis = (int)(face % 3);
    std::array<GlobalId, 3> first = CellIndex(face / 3), extent = {3, 3, 3};
    for (int d = 0; d < 3; ++d)
      first[d] -= d != axis;
    extent[axis] = 2;
    mark(first, extent);
  }
  return near;
}

GlobalId Lattice::CornerParticle(GlobalId i, GlobalId j, GlobalId k, int corner) const {
  const GlobalId point = ParticleId(i + (corner & 1), j + ((corner >> 1) & 1), k + (corner >> 2));
  if (split_points_.empty() || !split_flags_[point]) return point;
  const auto found = split_points_.find(point);
  return found == split_points_.end() ? point : found->second[7 - corner];
}

std::array<GlobalId, 8> Lattice::CornerParticles(GlobalId i, GlobalId j, GlobalId k) const {
  const GlobalId px = cells_[0] + 1, pxy = px * (cells_[1] + 1), base = ParticleId(i, j, k);
  const std::array<GlobalId, 8> point = {base,       base + 1,       base + px,       base + px + 1,
                                         base + pxy, base + pxy + 1, base + pxy + px, base + pxy + px + 1};
  if (split_points_.empty()) return point;
  std::array<GlobalId, 8> particle = point;
  for (int a = 0; a < 8; ++a)
    if (split_flags_[point[a]]) particle[a] = split_points_.find(point[a])->second[7 - a];
  return particle;
}

GlobalId Lattice::ParticleOwnerCell(GlobalId id) const {
  if (id >= GridPointCount()) return (id - GridPointCount()) / 8;
  const std::array<GlobalId, 3> p = ParticleIndex(id);
  return LowestAdjacentCell(p[0], p[1], p[2]);
}

GlobalId Lattice::ParentParticle(const Lattice &after, GlobalId id) const {
  const std::array<GlobalId, 3> cell = after.CellIndex(after.ParticleOwnerCell(id)),
                                point = after.ParticleIndex(id);
  const int corner = (int)((point[0] - cell[0]) + 2 * (point[1] - cell[1]) + 4 * (point[2] - cell[2]));
  return CornerParticle(cell[0], cell[1], cell[2], corner);
}

} // namespace mss
