// What the force model's set-up finds for each local cell (force_model.cpp), shared with the
// in-place separations (force_model_separation.cpp). Internal to the force model.
#pragma once

#include "simulation/force_batch_layout.hpp"
#include "simulation/force_model.hpp"

#include <cstdint>
#include <vector>

namespace mss {

/// Each cell's class, its sort key (material << 32 | the springs it owns) and its entry of
/// `springs` (non-interior cells; -1 for interior ones).
struct ForceModel::Classification {
  std::vector<CellClass> cell_class;
  std::vector<std::uint64_t> key;
  std::vector<std::int32_t> entry;
  std::vector<OwnedSprings> springs;
};

} // namespace mss
