// Checkpoints: DIR/checkpoint-<step>.h5, one file per checkpoint written collectively with
// parallel HDF5 in the natural particle order, so that any rank count can read it. It holds
// the state (positions, velocities and whatever the integrator carries), time, step, dt, the
// full options database of the run, the particle ids, a format version and a checksum of
// everything. A checkpoint is complete or absent: it is written under a temporary name,
// flushed and synced, then renamed; only then are checkpoints beyond the newest K deleted.
#pragma once

#include "partition/distributed_lattice.hpp"

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace mss {

constexpr int checkpoint_format_version = 1;

struct CheckpointHeader {
  int format_version = checkpoint_format_version;
  double time = 0, dt = 0, previous_time = 0;
  PetscInt step = 0;
  std::string integrator; ///< TS type the state belongs to
  std::string options;    ///< the run's whole options database ("-name value ...")
  GlobalId particles = 0, cells = 0;
  std::vector<std::string> vectors;       ///< names of the particle datasets (N x 3)
  std::vector<double> frame_times;        ///< frames written so far (to continue the series)
  std::vector<double> integrator_scalars; ///< scalar state of the integrator (e.g. BDF order and times)
  std::vector<double> tool_scalars;       ///< the tools' state (positions, live input), empty without tools
  std::vector<double> material_scalars;   ///< the cells' materials (Simulation::MaterialFingerprint)
  // topology changes: removed cells and separated faces (ids, exact in doubles), the events' state
  std::vector<double> removed_cells, separated_faces, topology_scalars;
  std::vector<double> frame_meshes; ///< per frame written: its mesh number, particles, cells
  std::vector<double> partition;    ///< after topology changes: the rank count, then each block's rank

  /// The optional small datasets: written when not empty, read when present.
  std::vector<std::pair<const char *, std::vector<double> *>> OptionalScalars() {
    return {{"tool_scalars", &tool_scalars},
            {"material_scalars", &material_scalars},
            {"removed_cells", &removed_cells},
            {"separated_faces", &separated_faces},
            {"topology_scalars", &topology_scalars},
            {"frame_meshes", &frame_meshes},
            {"partition", &partition}};
  }
};

/// Writes a checkpoint of the named particle vectors (bs 3, PETSc particle layout), named
/// checkpoint-<step, 19 digits>.h5 so that names sort by step. `own` lists the checkpoints of this
/// run, oldest first: the new one is added and the oldest beyond the newest `keep` are deleted;
/// no other file is touched. Collective.
/// Returns the file name through path. Fault injection for tests, not a user option: the
/// environment variable MSS_TEST_CHECKPOINT_PAUSE=S makes each write sleep S seconds after the
/// first dataset, so that a test can kill the run mid-write.
PetscErrorCode WriteCheckpoint(const DistributedLattice &lattice, const std::string &directory,
                               const CheckpointHeader &header,
                               const std::vector<std::pair<std::string, Vec>> &vectors, PetscInt keep,
                               std::vector<std::string> &own, std::string &path);

/// Reads and checks the header of a checkpoint (rank 0 reads, all ranks get it). A missing,
/// truncated, foreign or version-mismatched file is an input error naming the file.
PetscErrorCode ReadCheckpointHeader(MPI_Comm comm, const std::string &path, CheckpointHeader &header);

/// Reads the particle vectors into new particle vectors (caller destroys), after checking that
/// the particle ids match this lattice and that the checksum matches. Collective.
PetscErrorCode ReadCheckpointVectors(const DistributedLattice &lattice, const std::string &path,
                                     const CheckpointHeader &header, std::map<std::string, Vec> &vectors);

} // namespace mss
