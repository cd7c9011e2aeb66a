// The final state file DIR/final.h5, written collectively with parallel HDF5 (MPI-IO):
// datasets position and velocity (N x 3, rows in the order of dataset particle_id, the natural
// lattice index, increasing), attributes time and step. Written to a temporary name and
// renamed, so that the file is either complete or absent.
#pragma once

#include "partition/distributed_lattice.hpp"

#include <hdf5.h>

#include <string>

namespace mss {

/// velocities may be null (static runs): the dataset then holds zeros.
PetscErrorCode WriteStateFile(const DistributedLattice &lattice, const std::string &path,
                              Vec natural_positions, Vec natural_velocities, double time, PetscInt step);

/// Writes one (rows x columns) double dataset collectively; this rank's rows start at
/// row_offset. Used by the state file and the frames.
PetscErrorCode WriteDoubleDataset(hid_t location, const char *name, GlobalId rows, int columns,
                                  GlobalId row_offset, GlobalId local_rows, const double *values);
/// Same for int64.
PetscErrorCode WriteInt64Dataset(hid_t location, const char *name, GlobalId rows, int columns,
                                 GlobalId row_offset, GlobalId local_rows, const std::int64_t *values);
/// Opens (creates) a file for collective parallel writing.
PetscErrorCode CreateParallelFile(MPI_Comm comm, const std::string &path, hid_t *file);

} // namespace mss
