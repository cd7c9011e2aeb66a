// Lattice construction from a box, an analytic shape or a voxel mask.
#include "lattice/lattice.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace mss {

const char *LatticeShapeName(LatticeShape shape) {
  switch (shape) {
  case LatticeShape::box:
    return "box";
  case LatticeShape::sphere:
    return "sphere";
  case LatticeShape::cylinder:
    return "cylinder";
  case LatticeShape::ellipsoid:
    return "ellipsoid";
  case LatticeShape::labels:
    return "labels";
  default:
    return "mask";
  }
}

Lattice Lattice::Box(std::array<GlobalId, 3> cells, double spacing) {
  Lattice lattice;
  lattice.cells_ = cells;
  lattice.spacing_ = spacing;
  lattice.shape_ = LatticeShape::box;
  lattice.existing_cells_ = (cells[0] > 0 && cells[1] > 0 && cells[2] > 0) ? lattice.BoxCellCount() : 0;
  lattice.label_cell_counts_ = {lattice.existing_cells_};
  return lattice;
}

Lattice Lattice::Shape(LatticeShape shape, std::array<GlobalId, 3> cells, double spacing) {
  if (shape == LatticeShape::box || shape == LatticeShape::mask || shape == LatticeShape::labels)
    return Box(cells, spacing);
  Lattice lattice = Box(cells, spacing);
  lattice.shape_ = shape;
  if (lattice.existing_cells_ == 0) return lattice;
  std::array<double, 3> semi_axes = {0.5 * cells[0], 0.5 * cells[1], 0.5 * cells[2]};
  if (shape == LatticeShape::sphere) {
    const double radius = *std::min_element(semi_axes.begin(), semi_axes.end());
    semi_axes = {radius, radius, radius};
  }
  lattice.mask_.assign(lattice.BoxCellCount(), 0);
  GlobalId count = 0;
  for (GlobalId k = 0; k < cells[2]; ++k)
    for (GlobalId j = 0; j < cells[1]; ++j)
      for (GlobalId i = 0; i < cells[0]; ++i) {
        const double x = (i + 0.5 - 0.5 * cells[0]) / semi_axes[0];
        const double y = (j + 0.5 - 0.5 * cells[1]) / semi_axes[1];
        const double z = (k + 0.5 - 0.5 * cells[2]) / semi_axes[2];
        const double radial = x * x + y * y;
        const bool inside = shape == LatticeShape::cylinder ? radial <= 1.0 : radial + z * z <= 1.0;
        lattice.mask_[lattice.CellId(i, j, k)] = inside;
        count += inside;
      }
  lattice.existing_cells_ = count;
  lattice.label_cell_counts_ = {count};
  return lattice;
}

bool Lattice::HasBoxSize(size_t values, const char *what) {
  if (static_cast<GlobalId>(values) == BoxCellCount()) return true;
  mask_error_ = std::string(what) + " has " + std::to_string(values) + " values, expected " +
                std::to_string(BoxCellCount());
  existing_cells_ = 0;
  return false;
}

Lattice Lattice::Masked(std::array<GlobalId, 3> cells, double spacing, std::vector<std::uint8_t> mask) {
  Lattice lattice = Box(cells, spacing);
  lattice.shape_ = LatticeShape::mask;
  if (!lattice.HasBoxSize(mask.size(), "the lattice mask")) return lattice;
  GlobalId count = 0;
  for (std::uint8_t &value : mask) {
    if (value > 1) {
      lattice.mask_error_ = "the lattice mask holds the value " + std::to_string(int(value)) +
                            ": a mask value must be 0 (no cell) or 1 (cell)";
      break;
    }
    count += value;
  }
  lattice.mask_ = std::move(mask);
  lattice.existing_cells_ = count;
  lattice.label_cell_counts_ = {count};
  return lattice;
}

Lattice Lattice::Labeled(std::array<GlobalId, 3> cells, double spacing, std::vector<CellLabel> labels) {
  Lattice lattice = Box(cells, spacing);
  lattice.shape_ = LatticeShape::labels;
  if (!lattice.HasBoxSize(labels.size(), "the label map")) return lattice;
  lattice.mask_.resize(labels.size());
  for (size_t c = 0; c < labels.size(); ++c)
    lattice.mask_[c] = labels[c] != 0;
  lattice.labels_ = std::move(labels);
  lattice.CountLabels();
  return lattice;
}

void Lattice::CountLabels() {
  std::vector<GlobalId> counts(65536, 0);
  for (const CellLabel label : labels_)
    ++counts[label];
  labels_present_.clear(), label_cell_counts_.clear();
  existing_cells_ = 0;
  for (size_t label = 1; label < counts.size(); ++label)
    if (counts[label] > 0) {
      labels_present_.push_back((CellLabel)label);
      label_cell_counts_.push_back(counts[label]);
      existing_cells_ += counts[label];
    }
}

std::string Lattice::Validate() const {
  std::ostringstream message;
  if (cells_[0] < 1 || cells_[1] < 1 || cells_[2] < 1)
    message << "lattice_cells = " << cells_[0] << "," << cells_[1] << "," << cells_[2]
            << " is invalid: each of nx, ny, nz must be >= 1";
  else if (!(spacing_ > 0) || !std::isfinite(spacing_))
    message << "lattice_spacing = " << spacing_ << " is invalid: the spacing must be > 0 (metres)";
  else if (!mask_error_.empty())
    message << mask_error_;
  else if ((cells_[0] + 1) * (cells_[1] + 1) * (cells_[2] + 1) > (GlobalId(1) << 40))
    message << "lattice_cells = " << cells_[0] << "," << cells_[1] << "," << cells_[2]
            << " is too large: at most 2^40 particles in the bounding box";
  else if (existing_cells_ == 0)
    message << "the lattice has no cells: the " << LatticeShapeName(shape_) << " selects none of the "
            << BoxCellCount() << " cells of the box";
  return message.str();
}

std::array<GlobalId, 3> Lattice::CellIndex(GlobalId id) const {
  return {id % cells_[0], (id / cells_[0]) % cells_[1], id / (cells_[0] * cells_[1])};
}

std::array<GlobalId, 3> Lattice::ParticleIndex(GlobalId id) const {
  if (id >= GridPointCount()) { // a particle split off a lattice point: from its cell and corner
    const GlobalId offset = id - GridPointCount();
    const std::array<GlobalId, 3> cell = CellIndex(offset / 8);
    const int corner = (int)(offset % 8);
    return {cell[0] + (corner & 1), cell[1] + ((corner >> 1) & 1), cell[2] + (corner >> 2)};
  }
  const GlobalId px = cells_[0] + 1, py = cells_[1] + 1;
  return {id % px, (id / px) % py, id / (px * py)};
}

GlobalId Lattice::LowestAdjacentCell(GlobalId i, GlobalId j, GlobalId k) const {
  // Cells (i-1..i, j-1..j, k-1..k) in increasing id order: k slowest, then j, then i.
  for (GlobalId dk = 1; dk >= 0; --dk)
    for (GlobalId dj = 1; dj >= 0; --dj)
      for (GlobalId di = 1; di >= 0; --di)
        if (CellExists(i - di, j - dj, k - dk)) return CellId(i - di, j - dj, k - dk);
  return -1;
}

} // namespace mss
