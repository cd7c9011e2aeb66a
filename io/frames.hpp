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

  /// Writes the mesh file (mesh number `mesh`: frames/mesh.h5 for 0, else frames/mesh-N.h5);
  /// reference is the ghosted vector of rest positions. Collective.
  PetscErrorCode Setup(const DistributedLattice &lattice, Vec reference, const std::string &directory,
                       int mesh = 0);
  /// After a topology change: the next frames use a new mesh, on the new lattice (which, with
  /// reference, must live until the next change). The mesh file is written with the next frame
  /// or FlushMesh, so that changes between two frames write one mesh.
  PetscErrorCode ChangeMesh(const DistributedLattice &lattice, Vec reference);
  /// Writes the mesh of a change not yet written (before a checkpoint, which names the current
  /// mesh). Collective.
  PetscErrorCode FlushMesh();
  /// Writes one frame at `time` (positions and displacements, and the cell fields, the same
  /// names at every frame) and updates frames.xdmf. Collective.
  PetscErrorCode Write(double time, Vec positions, const std::vector<CellField> &cell_fields,
                       const std::vector<ParticleField> &particle_fields = {},
                       const std::vector<FrameSurface> &surfaces = {});
  PetscInt FrameCount() const { return (PetscInt)times_.size(); }
  const std::vector<double> &Times() const { return times_; }
  /// The current mesh number, then each frame's mesh number, particles, cells and separated
  /// faces (for a checkpoint).
  std::vector<double> Meshes() const;
  /// After a restart: the frames already written (their files stay) and their meshes (Meshes()).
  void ContinueSeries(const std::vector<double> &times, const std::vector<double> &meshes);

private:
  struct FrameMesh {
    int mesh = 0;
    GlobalId particles = 0, cells = 0, separated_faces = 0; ///< separated faces: quadrilaterals, 2 per face
  };
  static std::string MeshName(int mesh);
  /// The mesh file of the current mesh: connectivity, ids, reference positions, separated faces.
  PetscErrorCode WriteMesh(const DistributedLattice &lattice, Vec reference);
  /// The XDMF grid of one frame.
  std::string GridText(size_t frame) const;
  /// Rank 0: frames.xdmf after the newest frame; false when it cannot be written.
  bool UpdateIndex();

  const DistributedLattice *lattice_ = nullptr;
  long long index_end_ = -1; ///< offset of the closing tags in frames.xdmf; -1: write it whole
  std::string directory_;
  std::vector<double> times_;
  int mesh_ = 0;                         ///< the mesh of the next frames
  bool mesh_pending_ = false;            ///< a change whose mesh (mesh_ + 1) is not written yet
  Vec reference_ = nullptr;              ///< rest positions on lattice_ (the model's)
  GlobalId separated_faces_ = 0;         ///< quadrilaterals of separated faces in the current mesh
  std::vector<FrameMesh> frame_meshes_;  ///< per frame written
  std::vector<std::string> field_names_; ///< the cell fields of the frames written so far
  std::vector<std::pair<std::string, bool>> particle_fields_; ///< name, scalar
  std::vector<std::array<std::size_t, 2>> surface_sizes_;     ///< points, triangles
  std::vector<std::string> surface_names_;
  Vec natural_positions_ = nullptr, natural_reference_ = nullptr, cell_values_ = nullptr,
      natural_cell_values_ = nullptr;
};

} // namespace mss
