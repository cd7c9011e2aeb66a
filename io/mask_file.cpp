// Voxel mask input.
#include "io/mask_file.hpp"

#include "io/hdf5_call.hpp"

#include <unistd.h>

#include <vector>

namespace mss {

// Returns an empty string on success, else what is wrong with the file.
static std::string ReadMask(const std::string &file, hsize_t dims[3], std::vector<std::uint8_t> &values) {
  if (access(file.c_str(), R_OK) != 0) return "cannot read the mask file '" + file + "': check lattice_mask";
  DisableHdf5Errors();
  if (H5Fis_hdf5(file.c_str()) <= 0) return "the mask file '" + file + "' is not an HDF5 file";
  hid_t handle = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (handle < 0) return "cannot open the mask file '" + file + "'";
  std::string error;
  hid_t dataset = H5Dopen2(handle, "mask", H5P_DEFAULT);
  if (dataset < 0)
    error = "the mask file '" + file + "' has no dataset 'mask'";
  else {
    hid_t space = H5Dget_space(dataset);
    hid_t type = H5Dget_type(dataset);
    if (H5Sget_simple_extent_ndims(space) != 3)
      error = "the dataset 'mask' in '" + file + "' must be 3-D (nx, ny, nz)";
    else if (H5Tget_class(type) != H5T_INTEGER)
      error = "the dataset 'mask' in '" + file + "' must hold integers (uint8: 0 or 1)";
    else {
      H5Sget_simple_extent_dims(space, dims, nullptr);
      std::vector<std::uint8_t> ijk(dims[0] * dims[1] * dims[2]);
      if (H5Dread(dataset, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, ijk.data()) < 0)
        error = "cannot read the dataset 'mask' in '" + file + "' (truncated or corrupted file?)";
      else { // (i, j, k) with k fastest in the file -> lattice order with i fastest
        values.assign(ijk.size(), 0);
        for (hsize_t i = 0; i < dims[0]; ++i)
          for (hsize_t j = 0; j < dims[1]; ++j)
            for (hsize_t k = 0; k < dims[2]; ++k)
              values[i + dims[0] * (j + dims[1] * k)] = ijk[k + dims[2] * (j + dims[1] * i)];
      }
    }
    H5Tclose(type);
    H5Sclose(space);
    H5Dclose(dataset);
  }
  H5Fclose(handle);
  return error;
}

PetscErrorCode ReadMaskLattice(MPI_Comm comm, const std::string &file, double spacing, Lattice &lattice) {
  PetscMPIInt rank;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  hsize_t dims[3] = {0, 0, 0};
  std::vector<std::uint8_t> values;
  std::string error;
  if (rank == 0) error = ReadMask(file, dims, values);
  int length = (int)error.size();
  PetscCallMPI(MPI_Bcast(&length, 1, MPI_INT, 0, comm));
  error.resize(length);
  PetscCallMPI(MPI_Bcast(error.data(), length, MPI_CHAR, 0, comm));
  PetscCheck(error.empty(), comm, PETSC_ERR_USER_INPUT, "%s", error.c_str());
  unsigned long long shape[3] = {dims[0], dims[1], dims[2]};
  PetscCallMPI(MPI_Bcast(shape, 3, MPI_UNSIGNED_LONG_LONG, 0, comm));
  values.resize(shape[0] * shape[1] * shape[2]);
  PetscCallMPI(MPI_Bcast(values.data(), (int)values.size(), MPI_UINT8_T, 0, comm));
  lattice = Lattice::Masked({(GlobalId)shape[0], (GlobalId)shape[1], (GlobalId)shape[2]}, spacing,
                            std::move(values));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
