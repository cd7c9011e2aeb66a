// The cubic lattice: a bounding box of nx*ny*nz cells of spacing h, of which a subset exists
// (the whole box, an analytic shape, a voxel mask or a label map) and carries a label (its
// material: 1 unless a label map gives others). Global ids are the natural lattice
// indices of the bounding box, so that anything keyed by them is independent of the partition.
// Pure C++, no MPI.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

namespace mss {

using GlobalId = std::int64_t;

/// Which cells of the bounding box exist.
enum class LatticeShape { box, sphere, cylinder, ellipsoid, mask, labels };

/// A cell's label: 0 is no cell, 1..65535 a material.
using CellLabel = std::uint16_t;

const char *LatticeShapeName(LatticeShape shape);

class Lattice {
public:
  /// The box of cells, all existing.
  static Lattice Box(std::array<GlobalId, 3> cells, double spacing);
  /// Cells whose centre lies inside the shape inscribed in the box (sphere: radius min(n)/2,
  /// cylinder: axis along z, ellipsoid: semi-axes n/2).
  static Lattice Shape(LatticeShape shape, std::array<GlobalId, 3> cells, double spacing);
  /// Cells where mask[i + nx (j + ny k)] == 1.
  static Lattice Masked(std::array<GlobalId, 3> cells, double spacing, std::vector<std::uint8_t> mask);
  /// Cells where labels[i + nx (j + ny k)] != 0, each with its label.
  static Lattice Labeled(std::array<GlobalId, 3> cells, double spacing, std::vector<CellLabel> labels);

  /// Empty when the lattice is usable, else a message naming what to change.
  std::string Validate() const;

  const std::array<GlobalId, 3> &Cells() const { return cells_; }
  double Spacing() const { return spacing_; }
  LatticeShape Shape() const { return shape_; }
  GlobalId BoxCellCount() const { return cells_[0] * cells_[1] * cells_[2]; }
  /// Number of existing cells.
  GlobalId CellCount() const { return existing_cells_; }

  GlobalId CellId(GlobalId i, GlobalId j, GlobalId k) const { return i + cells_[0] * (j + cells_[1] * k); }
  GlobalId ParticleId(GlobalId i, GlobalId j, GlobalId k) const {
    return i + (cells_[0] + 1) * (j + (cells_[1] + 1) * k);
  }
  /// Lattice coordinates of a cell, or of a particle's lattice point, from its id.
  std::array<GlobalId, 3> CellIndex(GlobalId id) const;
  std::array<GlobalId, 3> ParticleIndex(GlobalId id) const;

  /// Whether every cell of the box exists (no shape, mask, label map or removal).
  bool IsFullBox() const { return mask_.empty(); }
  /// Whether cell (i, j, k) exists; false outside the box.
  bool CellExists(GlobalId i, GlobalId j, GlobalId k) const {
    if (i < 0 || j < 0 || k < 0 || i >= cells_[0] || j >= cells_[1] || k >= cells_[2]) return false;
    return mask_.empty() || mask_[CellId(i, j, k)] != 0;
  }
  /// Whether the cell of id `cell` (a cell of the box) exists.
  bool CellExists(GlobalId cell) const { return mask_.empty() || mask_[cell] != 0; }
  /// Label of cell (i, j, k): 0 where no cell exists, 1 everywhere without a label map.
  CellLabel Label(GlobalId i, GlobalId j, GlobalId k) const {
    if (!CellExists(i, j, k)) return 0;
    return labels_.empty() ? CellLabel(1) : labels_[CellId(i, j, k)];
  }
  CellLabel Label(GlobalId cell) const {
    const auto index = CellIndex(cell);
    return Label(index[0], index[1], index[2]);
  }
  /// The labels of the existing cells, increasing, and how many cells carry each.
  const std::vector<CellLabel> &Labels() const { return labels_present_; }
  const std::vector<GlobalId> &LabelCellCounts() const { return label_cell_counts_; }
  /// Reference position of particle (i, j, k): origin at the box corner.
  std::array<double, 3> ParticlePosition(GlobalId i, GlobalId j, GlobalId k) const {
    return {spacing_ * i, spacing_ * j, spacing_ * k};
  }
  /// The existing cell of lowest id among the up to 8 cells around particle (i, j, k), or -1.
  GlobalId LowestAdjacentCell(GlobalId i, GlobalId j, GlobalId k) const;

  // Topology changes during a run (lattice/topology.cpp): cells removed, faces separated. A
  // lattice point touched by a separated face holds one particle per group of its cells still
  // joined through faces that are not separated; the group with the point's lowest cell keeps the
  // point's id, every other group gets GridPointCount() + 8 c + a from its lowest cell c and the
  // point's corner a in c. Ids depend on the topology alone, never on the partition.

  /// Number of lattice points of the bounding box: particle ids below it are lattice points.
  GlobalId GridPointCount() const { return (cells_[0] + 1) * (cells_[1] + 1) * (cells_[2] + 1); }
  /// Id of the face between cell `low` and its neighbour along +axis.
  static GlobalId FaceId(GlobalId low, int axis) { return 3 * low + axis; }
  bool FaceSeparated(GlobalId face) const;
  /// Separated faces between two existing cells, increasing; removed cells, increasing.
  const std::vector<GlobalId> &SeparatedFaces() const { return separated_faces_; }
  const std::vector<GlobalId> &RemovedCells() const { return removed_cells_; }
  bool HasTopologyChanges() const { return !separated_faces_.empty() || !removed_cells_.empty(); }
  /// Removes the given existing cells (others are ignored); returns how many were removed.
  GlobalId RemoveCells(const std::vector<GlobalId> &cells);
  /// Separates the given faces between two existing cells (others are ignored); returns how many
  /// were new.
  GlobalId SeparateFaces(const std::vector<GlobalId> &faces);
  /// What a separation changed: the faces it separated (increasing), the existing cells with a
  /// corner at a corner of one of them (increasing: the only cells whose corner particles, class or
  /// owned springs can have changed) and the particles it made, each with the particle it was
  /// split from (increasing ids; a separation never changes the id of a particle that exists).
  struct Separation {
    std::vector<GlobalId> faces, cells;
    std::vector<std::array<GlobalId, 2>> particles; ///< (new id, parent id)
  };
  /// SeparateFaces, telling what changed.
  Separation SeparateFacesReporting(const std::vector<GlobalId> &faces);
  /// What a removal changed: the cells it removed (increasing), the existing cells within one cell
  /// of one of them (increasing: the only cells whose class, owned springs or corner particles can
  /// have changed), the particles at a corner of a removed cell that some cell still uses (their
  /// masses change) and those no cell uses any more (dropped), increasing; and the particles it
  /// made, each with the particle its cells used before (increasing ids): at a split lattice point
  /// a group of cells that lost its lowest cell, or fell apart, takes a new id (the point's own
  /// where the group of the point's lowest cell is gone).
  struct Removal {
    std::vector<GlobalId> cells, reached, particles, dropped;
    std::vector<std::array<GlobalId, 2>> made; ///< (new id, parent id)
  };
  /// RemoveCells, telling what changed.
  Removal RemoveCellsReporting(const std::vector<GlobalId> &cells);
  /// Particle id of corner a of existing cell (i, j, k).
  GlobalId CornerParticle(GlobalId i, GlobalId j, GlobalId k, int corner) const;
  /// The particle ids of the 8 corners of existing cell (i, j, k), corner a = di + 2 dj + 4 dk.
  std::array<GlobalId, 8> CornerParticles(GlobalId i, GlobalId j, GlobalId k) const;
  /// The existing cell of lowest id among those using particle `id` (its owner), or -1.
  GlobalId ParticleOwnerCell(GlobalId id) const;
  /// Whether the lattice point (i, j, k) touches a separated face (its cells may hold several
  /// particles there).
  bool IsSplitPoint(GlobalId i, GlobalId j, GlobalId k) const;
  /// The same for the lattice point of id `point` (below GridPointCount()).
  bool IsSplitPoint(GlobalId point) const { return !split_points_.empty() && split_flags_[point]; }
  /// Per cell of the box: whether a change of this lattice that removes `cells` and separates
  /// `faces` reaches it: a cell within one cell of a removed one, or with a corner at a corner of a
  /// separated face. What depends on a cell's neighbours (its class, the springs it owns) can
  /// change only there.
  std::vector<bool> CellsNearChange(const std::vector<GlobalId> &cells,
                                    const std::vector<GlobalId> &faces) const;
  /// The particle of `before` (this lattice before a change) that particle `id` of `after` comes
  /// from: the one its owner cell held at the same corner.
  GlobalId ParentParticle(const Lattice &after, GlobalId id) const;

private:
  std::array<GlobalId, 3> cells_ = {0, 0, 0};
  double spacing_ = 0;
  LatticeShape shape_ = LatticeShape::box;
  std::vector<std::uint8_t> mask_; ///< empty: the whole box exists
  std::vector<CellLabel> labels_;  ///< empty: every existing cell has label 1
  std::vector<CellLabel> labels_present_ = {1};
  std::vector<GlobalId> label_cell_counts_ = {0};
  /// Fills labels_present_ and label_cell_counts_.
  void CountLabels();
  /// Whether `values` is one per cell of the box; else records the error naming `what`.
  bool HasBoxSize(size_t values, const char *what);
  GlobalId existing_cells_ = 0;
  std::string mask_error_;
  std::vector<GlobalId> separated_faces_, removed_cells_;
  /// Split lattice points: the particle id of each of the 8 cells around the point (slot
  /// di + 2 dj + 4 dk for cell (i - 1 + di, j - 1 + dj, k - 1 + dk)), -1 where no cell exists.
  std::unordered_map<GlobalId, std::array<GlobalId, 8>> split_points_;
  std::vector<bool> split_flags_; ///< per lattice point: whether split_points_ holds it (a fast test)
  /// The faces of `faces` between two existing cells not yet separated, increasing.
  std::vector<GlobalId> NewSeparations(const std::vector<GlobalId> &faces) const;
  /// Recomputes split_points_ for the lattice points in `points`.
  void UpdateSplitPoints(const std::vector<GlobalId> &points);
};

} // namespace mss
