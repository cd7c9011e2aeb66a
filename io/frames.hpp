// Frames for ParaView: DIR/frames.xdmf, a temporal collection of hexahedral grids, with the mesh
// in DIR/frames/mesh.h5 (connectivity in natural particle order, reference positions) and one
// HDF5 file per frame, DIR/frames/frame-NNNNNN.h5 (positions and displacement per particle,
// V/V0 and the largest spring strain per cell), all written collectively in the natural
// (partition-independent) order. Each file is written to a temporary name and renamed, and the
// XDMF index is rewritten after every frame, so a killed run leaves a readable series.
#pragma once

#include "simulation/force_model.hpp"

#include <string>
#include <vector>

namespace mss {

class FrameWriter {
public:
  FrameWriter() = default;
  FrameWriter(const FrameWriter &) = delete;
  FrameWriter &operator=(const FrameWriter &) = delete;
  ~FrameWriter();

  /// Writes the mesh file. Collective.
  PetscErrorCode Setup(const ForceModel &model, const std::string &directory);
  /// Writes one frame at `time` and updates frames.xdmf. Collective.
  PetscErrorCode Write(double time, Vec positions);
  PetscInt FrameCount() const { return (PetscInt)times_.size(); }
  const std::vector<double> &Times() const { return times_; }
  /// After a restart: the frames already written (their files stay); history.csv is cut to them.
  PetscErrorCode ContinueSeries(const std::vector<double> &times);

private:
  const ForceModel *model_ = nullptr;
  std::string directory_;
  std::vector<double> times_;
  Vec natural_positions_ = nullptr, natural_reference_ = nullptr, cell_values_ = nullptr,
      natural_cell_values_ = nullptr;
};

} // namespace mss
