// Frames for ParaView: DIR/frames.xdmf, a temporal collection of hexahedral grids, with the mesh
// in DIR/frames/mesh.h5 (connectivity in natural particle order, reference positions) and one
// HDF5 file per frame, DIR/frames/frame-NNNNNN.h5 (positions and displacement per particle,
// V/V0 and the largest spring strain per cell), all written collectively in the natural
// (partition-independent) order. Each file is written to a temporary name and renamed, and the
// XDMF index is rewritten after every frame, so a killed run leaves a readable series.
#pragma once

#include "partition/distributed_lattice.hpp"

#include <string>
#include <vector>

namespace mss {

/// A value per local cell (in the lattice's local cell order), written under `name`.
struct CellField {
  std::string name;
  std::vector<double> values;
};

class FrameWriter {
public:
  FrameWriter() = default;
  FrameWriter(const FrameWriter &) = delete;
  FrameWriter &operator=(const FrameWriter &) = delete;
  ~FrameWriter();

  /// Writes the mesh file; reference is the ghosted vector of rest positions. Collective.
  PetscErrorCode Setup(const DistributedLattice &lattice, Vec reference, const std::string &directory);
  /// Writes one frame at `time` (positions and displacements, and the cell fields, the same
  /// names at every frame) and updates frames.xdmf. Collective.
  PetscErrorCode Write(double time, Vec positions, const std::vector<CellField> &cell_fields);
  PetscInt FrameCount() const { return (PetscInt)times_.size(); }
  const std::vector<double> &Times() const { return times_; }
  /// After a restart: the frames already written (their files stay).
  void ContinueSeries(const std::vector<double> &times) { times_ = times; }

private:
  const DistributedLattice *lattice_ = nullptr;
  std::string directory_;
  std::vector<double> times_;
  std::vector<std::string> field_names_; ///< the cell fields of the frames written so far
  Vec natural_positions_ = nullptr, natural_reference_ = nullptr, cell_values_ = nullptr,
      natural_cell_values_ = nullptr;
};

} // namespace mss
