// The connected parts of a lattice: cells that share a particle (a face, an edge or a corner)
// belong to the same part. Every rank holds the whole lattice, so this needs no communication.
#pragma once

#include "lattice/faces.hpp"
#include "lattice/lattice.hpp"

#include <array>
#include <vector>

namespace mss {

struct LatticePart {
  GlobalId cells = 0;
  GlobalId first_cell = -1;               ///< the cell of lowest id
  std::array<bool, face_count> on_face{}; ///< whether one of its particles lies on the face's plane
};

/// The parts of the lattice, ordered by their first cell.
std::vector<LatticePart> FindLatticeParts(const Lattice &lattice);

} // namespace mss
