// Connected parts by union-find over the existing cells and their 26 neighbours (those holding a
// common particle).
#include "lattice/components.hpp"

#include <numeric>

namespace mss {

namespace {

GlobalId Root(std::vector<GlobalId> &parent, GlobalId cell) {
  while (parent[cell] != cell)
    cell = parent[cell] = parent[parent[cell]];
  return cell;
}

// Whether neighbouring cells a and b (offset d, each component -1, 0 or 1) hold a common
// particle: after a topology change the lattice points they share may hold one each.
bool ShareParticle(const Lattice &lattice, GlobalId i, GlobalId j, GlobalId k, const GlobalId (&d)[3]) {
  if (!lattice.HasTopologyChanges()) return true;
  for (int corner = 0; corner < 8; ++corner) {
    const int offset[3] = {corner & 1, (corner >> 1) & 1, corner >> 2};
    int other = 0; // the same lattice point's corner in the neighbour, if it holds it
    bool common = true;
    for (int axis = 0; axis < 3; ++axis) {
      const GlobalId there = offset[axis] - d[axis];
      common &= there == 0 || there == 1;
      other |= (int)(there & 1) << axis;
    }
    if (common && lattice.CornerParticle(i, j, k, corner) ==
                      lattice.CornerParticle(i + d[0], j + d[1], k + d[2], other))
      return true;
  }
  return false;
}

} // namespace

std::vector<LatticePart> FindLatticeParts(const Lattice &lattice) {
  const std::array<GlobalId, 3> &n = lattice.Cells();
  std::vector<GlobalId> parent((size_t)lattice.BoxCellCount());
  std::iota(parent.begin(), parent.end(), 0);
  for (GlobalId k = 0; k < n[2]; ++k)
    for (GlobalId j = 0; j < n[1]; ++j)
      for (GlobalId i = 0; i < n[0]; ++i) {
        if (!lattice.CellExists(i, j, k)) continue;
        // the 13 neighbours of higher id cover every pair once
        for (GlobalId dk = 0; dk <= 1; ++dk)
          for (GlobalId dj = (dk ? -1 : 0); dj <= 1; ++dj)
            for (GlobalId di = (dk || dj ? -1 : 1); di <= 1; ++di) {
              if (!lattice.CellExists(i + di, j + dj, k + dk) ||
                  !ShareParticle(lattice, i, j, k, {di, dj, dk}))
                continue;
              const GlobalId a = Root(parent, lattice.CellId(i, j, k)),
                             b = Root(parent, lattice.CellId(i + di, j + dj, k + dk));
              if (a != b) parent[std::max(a, b)] = std::min(a, b);
            }
      }
  std::vector<LatticePart> parts;
  std::vector<GlobalId> part_of_root(parent.size(), -1);
  for (GlobalId k = 0; k < n[2]; ++k)
    for (GlobalId j = 0; j < n[1]; ++j)
      for (GlobalId i = 0; i < n[0]; ++i) {
        if (!lattice.CellExists(i, j, k)) continue;
        const GlobalId cell = lattice.CellId(i, j, k), root = Root(parent, cell);
        if (part_of_root[root] < 0) {
          part_of_root[root] = (GlobalId)parts.size();
          parts.push_back(LatticePart{});
          parts.back().first_cell = cell;
        }
        LatticePart &part = parts[part_of_root[root]];
        ++part.cells;
        const GlobalId index[3] = {i, j, k};
        for (int face = 0; face < face_count; ++face) {
          const int axis = FaceAxis(face);
          if (index[axis] == (FaceIsHigh(face) ? n[axis] - 1 : 0)) part.on_face[face] = true;
        }
      }
  return parts;
}

} // namespace mss
