// Reads a voxel mask: an HDF5 file with a 3-D uint8 dataset "mask" of shape (nx, ny, nz),
// mask[i][j][k] = 1 where cell (i, j, k) exists. Read on rank 0 and broadcast.
#pragma once

#include "lattice/lattice.hpp"

#include "common/petsc_compat.hpp"

#include <string>

namespace mss {

/// Builds the masked lattice; a missing file, a missing or malformed dataset is an input error
/// naming the file.
PetscErrorCode ReadMaskLattice(MPI_Comm comm, const std::string &file, double spacing, Lattice &lattice);

} // namespace mss
