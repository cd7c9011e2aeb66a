// Parallel HDF5 output of the final state.
#include "io/state_file.hpp"

#include "io/hdf5_call.hpp"

#include <cstdio>
#include <vector>

namespace mss {

PetscErrorCode CreateParallelFile(MPI_Comm comm, const std::string &path, hid_t *file) {
  PetscFunctionBeginUser;
  DisableHdf5Errors();
  hid_t access = H5Pcreate(H5P_FILE_ACCESS);
  Hdf5Call(H5Pset_fapl_mpio(access, comm, MPI_INFO_NULL));
  *file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access);
  H5Pclose(access);
  int ok = *file >= 0;
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &ok, 1, MPI_INT, MPI_MIN, comm));
  PetscCheck(ok, comm, PETSC_ERR_FILE_WRITE, "cannot create the HDF5 file '%s': check output_dir",
             path.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

static PetscErrorCode WriteDataset(hid_t location, const char *name, hid_t type, GlobalId rows, int columns,
                                   GlobalId row_offset, GlobalId local_rows, const void *values) {
  PetscFunctionBeginUser;
  const int rank = columns > 1 ? 2 : 1;
  hsize_t dims[2] = {(hsize_t)rows, (hsize_t)columns}, start[2] = {(hsize_t)row_offset, 0},
          count[2] = {(hsize_t)local_rows, (hsize_t)columns};
  hid_t file_space = H5Screate_simple(rank, dims, nullptr);
  hid_t dataset = H5Dcreate2(location, name, type, file_space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  PetscCheck(AllRanksSucceeded(location, dataset >= 0), PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE,
             "cannot create the HDF5 dataset '%s': is the disk full?", name);
  if (rows == 0) { // an empty dataset: nothing to write
    H5Dclose(dataset);
    H5Sclose(file_space);
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  hid_t memory_space = H5Screate_simple(rank, count, nullptr);
  if (local_rows > 0)
    Hdf5Call(H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, nullptr, count, nullptr));
  else
    H5Sselect_none(file_space), H5Sselect_none(memory_space);
  hid_t transfer = H5Pcreate(H5P_DATASET_XFER);
  Hdf5Call(H5Pset_dxpl_mpio(transfer, H5FD_MPIO_COLLECTIVE));
  static const double nothing = 0; // HDF5 wants a buffer even when this rank writes no rows
  const bool written =
      H5Dwrite(dataset, type, memory_space, file_space, transfer, values ? values : &nothing) >= 0;
  PetscCheck(AllRanksSucceeded(location, written), PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE,
             "cannot write the HDF5 dataset '%s': is the disk full?", name);
  H5Pclose(transfer);
  H5Sclose(memory_space);
  H5Dclose(dataset);
  H5Sclose(file_space);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode WriteDoubleDataset(hid_t location, const char *name, GlobalId rows, int columns,
                                  GlobalId row_offset, GlobalId local_rows, const double *values) {
  return WriteDataset(location, name, H5T_NATIVE_DOUBLE, rows, columns, row_offset, local_rows, values);
}

PetscErrorCode WriteInt64Dataset(hid_t location, const char *name, GlobalId rows, int columns,
                                 GlobalId row_offset, GlobalId local_rows, const std::int64_t *values) {
  return WriteDataset(location, name, H5T_NATIVE_INT64, rows, columns, row_offset, local_rows, values);
}

static PetscErrorCode WriteScalarAttribute(hid_t location, const char *name, hid_t type, const void *value) {
  PetscFunctionBeginUser;
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t attribute = H5Acreate2(location, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  Hdf5CollectiveCall(location, H5Awrite(attribute, type, value));
  H5Aclose(attribute);
  H5Sclose(space);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode WriteStateFile(const DistributedLattice &lattice, const std::string &path,
                              Vec natural_positions, Vec natural_velocities, double time, PetscInt step) {
  PetscFunctionBeginUser;
  const std::string temporary = path + ".tmp";
  hid_t file;
  PetscCall(CreateParallelFile(lattice.Comm(), temporary, &file));
  const GlobalId rows = lattice.GlobalParticleCount(), offset = lattice.NaturalOffset(),
                 local = (GlobalId)lattice.NaturalIds().size();
  const PetscScalar *x;
  PetscCall(VecGetArrayRead(natural_positions, &x));
  PetscCall(WriteDoubleDataset(file, "position", rows, 3, offset, local, x));
  PetscCall(VecRestoreArrayRead(natural_positions, &x));
  if (natural_velocities) {
    PetscCall(VecGetArrayRead(natural_velocities, &x));
    PetscCall(WriteDoubleDataset(file, "velocity", rows, 3, offset, local, x));
    PetscCall(VecRestoreArrayRead(natural_velocities, &x));
  } else {
    std::vector<double> zeros(3 * local, 0.0);
    PetscCall(WriteDoubleDataset(file, "velocity", rows, 3, offset, local, zeros.data()));
  }
  PetscCall(WriteInt64Dataset(file, "particle_id", rows, 1, offset, local, lattice.NaturalIds().data()));
  const long long step_value = step;
  PetscCall(WriteScalarAttribute(file, "time", H5T_NATIVE_DOUBLE, &time));
  PetscCall(WriteScalarAttribute(file, "step", H5T_NATIVE_LLONG, &step_value));
  Hdf5CollectiveCall(file, H5Fflush(file, H5F_SCOPE_GLOBAL));
  Hdf5Call(H5Fclose(file));
  PetscMPIInt rank;
  PetscCallMPI(MPI_Comm_rank(lattice.Comm(), &rank));
  int renamed = 1;
  if (rank == 0) renamed = std::rename(temporary.c_str(), path.c_str()) == 0;
  PetscCallMPI(MPI_Bcast(&renamed, 1, MPI_INT, 0, lattice.Comm()));
  PetscCheck(renamed, lattice.Comm(), PETSC_ERR_FILE_WRITE, "cannot rename '%s' to '%s'", temporary.c_str(),
             path.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
