// Label maps: the lattice of a segmented image, one label (a material) per cell, from an HDF5 file
// (an integer dataset "labels" of shape (nx, ny, nz), cells of lattice_spacing) or a NIfTI-1 or
// NIfTI-2 image (.nii, .nii.gz: voxel size, units and axes from its header). Read on rank 0 and
// broadcast; every defect of the file is one input error naming it.
#pragma once

#include "lattice/lattice.hpp"

#include "common/petsc_compat.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace mss {

/// What the label file said about its own geometry (for the summary).
struct LabelImage {
  std::string format;                           ///< "hdf5" or "nifti1" / "nifti2"
  std::array<GlobalId, 3> voxels = {0, 0, 0};   ///< the image's voxels along the lattice axes
  std::array<double, 3> voxel_size = {0, 0, 0}; ///< m, along the lattice axes
  std::string axes = "ijk"; ///< NIfTI: the image axes the lattice's x, y, z follow, e.g. "+i+j+k", "-j+i+k"
  std::array<double, 3> origin = {0, 0, 0}; ///< NIfTI: world position (m) of the lattice's corner
  bool resampled = false;                   ///< cells differ from voxels (label at each cell centre)
};

/// Reads the label file. spacing > 0: the cells' edge (the image is resampled onto it when its
/// voxels differ: each cell takes the label of the voxel that holds its centre); spacing == 0: the
/// image's own voxel size, which must then be a cube.
PetscErrorCode ReadLabelLattice(MPI_Comm comm, const std::string &file, double spacing, Lattice &lattice,
                                LabelImage &image);

/// Reads the 3-D integer dataset (uint8 or uint16) of an HDF5 file in lattice order (i fastest);
/// kind ("mask", "label") names the file in messages. Returns an empty string, or what is wrong.
std::string ReadHdf5Volume(const std::string &file, const char *dataset, const char *kind,
                           std::array<GlobalId, 3> &count, std::vector<std::int64_t> &values);

/// Whether the file name says NIfTI (.nii or .nii.gz).
bool IsNiftiFileName(const std::string &file);

} // namespace mss
