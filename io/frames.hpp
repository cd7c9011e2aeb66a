// Frames for ParaView: DIR/frames.xdmf, a temporal collection of hexahedral grids, with the mesh
// in DIR/frames/mesh.h5 (connectivity in natural particle order, reference positions) and one
// HDF5 file per frame, DIR/frames/frame-NNNNNN.h5 (positions and displacement per particle,
// V/V0 and the largest spring strain per cell), all written collectively in the natural
// (partition-independent) order. Each frame file is written to a temporary name and renamed, and
// the XDMF index gets each new frame appended in place (constant cost per frame), so a killed run
// leaves a readable series.
#pragma once

#include "partition/distributed_lattice.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace mss {

/// A value per local cell (in the lattice's local cell order), written under `name`.
struct CellField {
  std::string name;
  std::vector<double> values;
};

/// A particle vector (bs 3), written under `name` as a vector, or its first component as a scalar.
struct ParticleField {
  std::string name;
  Vec values;
  bool scalar = false;
};

/// A triangulated surface beside the body (a tool), its own grid in each frame.
struct FrameSurface {
  std::string name;
  std::vector<double> points;          ///< x, y, z per point
  std::vector<std::int64_t> triangles; ///< three point indices per triangle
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
  PetscErrorCode Write(double time, Vec positions, const std::vector<CellField> &cell_fields,
                       const std::vector<ParticleField> &particle_fields = {},
                       const std::vector<FrameSurface> &surfaces = {});
  PetscInt FrameCount() const { return (PetscInt)times_.size(); }
  const std::vector<double> &Times() const { return times_; }
  /// After a restart: the frames already written (their files stay).
  void ContinueSeries(const std::vector<double> &times) {
    times_ = times;
    index_end_ = -1;
  }

private:
  /// The XDMF grid of one frame.
  std::string GridText(size_t frame, GlobalId particles, GlobalId cells) const;
  /// Rank 0: frames.xdmf after the newest frame; false when it cannot be written.
  bool UpdateIndex(GlobalId particles, GlobalId cells);

  const DistributedLattice *lattice_ = nullptr;
  long long index_end_ = -1; ///< offset of the closing tags in frames.xdmf; -1: write it whole
  std::string directory_;
  std::vector<double> times_;
  std::vector<std::string> field_names_; ///< the cell fields of the frames written so far
  std::vector<std::pair<std::string, bool>> particle_fields_; ///< name, scalar
  std::vector<std::array<std::size_t, 2>> surface_sizes_;     ///< points, triangles
  std::vector<std::string> surface_names_;
  Vec natural_positions_ = nullptr, natural_reference_ = nullptr, cell_values_ = nullptr,
      natural_cell_values_ = nullptr;
};

} // namespace mss
