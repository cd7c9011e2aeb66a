// Voxel mask input.
#include "io/mask_file.hpp"

#include "io/hdf5_call.hpp"
#include "io/label_image.hpp"

#include <unistd.h>

#include <vector>

namespace mss {

// Returns an empty string on success, else what is wrong with the file.
static std::string ReadMask(const std::string &file, hsize_t dims[3], std::vector<std::uint8_t> &values) {
  if (access(file.c_str(), R_OK) != 0) return "cannot read the mask file '" + file + "': check lattice_mask";
  std::array<GlobalId, 3> count = {0, 0, 0};
  std::vector<std::int64_t> read;
  const std::string error = ReadHdf5Volume(file, "mask", "mask", count, read);
  if (!error.empty()) return error;
  values.resize(read.size());
  for (size_t n = 0; n < read.size(); ++n) {
    if (read[n] != 0 && read[n] != 1)
      return "the lattice mask holds the value " + std::to_string(read[n]) +
             ": a mask value must be 0 (no cell) or 1 (cell)";
    values[n] = (std::uint8_t)read[n];
  }
  for (int d = 0; d < 3; ++d)
    dims[d] = (hsize_t)count[d];
  return "";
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
