// Connected parts by union-find over the existing cells and their 26 neighbours.
#include "lattice/components.hpp"

#include <numeric>

namespace mss {

namespace {

GlobalId Root(std::vector<GlobalId> &parent, GlobalId cell) {
  while (parent[cell] != cell)
    cell = parent[cell] = parent[parent[cell]];
  return cell;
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
              if (!lattice.CellExists(i + di, j + dj, k + dk)) continue;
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
