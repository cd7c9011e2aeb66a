// One error macro for HDF5 calls, of the same shape as PetscCall: a negative return becomes a
// PETSc error naming the call. HDF5's own error stack printing is switched off by DisableHdf5Errors.
#pragma once

#include "common/petsc_compat.hpp"

#include <hdf5.h>

#define Hdf5Call(call)                                                                                       \
  do {                                                                                                       \
    if ((call) < 0) SETERRQ(PETSC_COMM_SELF, PETSC_ERR_LIB, "HDF5 call failed: %s", #call);                  \
  } while (0)

/// For the collective calls of parallel HDF5: every rank of the file's communicator learns whether
/// the call failed on any of them, and all fail together (one rank failing alone, e.g. on a full
/// disk, would leave the others waiting in the next collective call).
#define Hdf5CollectiveCall(location, call)                                                                   \
  do {                                                                                                       \
    const bool succeeded_ = (call) >= 0;                                                                     \
    PetscCheck(mss::AllRanksSucceeded(location, succeeded_), PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE,          \
               "HDF5 call failed on a rank (%s): is the disk full or the output directory unwritable?",      \
               #call);                                                                                       \
  } while (0)

namespace mss {
/// Whether `succeeded` holds on every rank of the communicator of the file holding location
/// (collective over it; true at once for a file not opened with MPI-IO).
inline bool AllRanksSucceeded(hid_t location, bool succeeded) {
  hid_t file = H5Iget_file_id(location);
  hid_t access = file >= 0 ? H5Fget_access_plist(file) : -1;
  MPI_Comm comm = MPI_COMM_NULL;
  MPI_Info info = MPI_INFO_NULL;
  int all = succeeded;
  if (access >= 0 && H5Pget_driver(access) == H5FD_MPIO && H5Pget_fapl_mpio(access, &comm, &info) >= 0) {
    MPI_Allreduce(MPI_IN_PLACE, &all, 1, MPI_INT, MPI_MIN, comm);
    MPI_Comm_free(&comm);
    if (info != MPI_INFO_NULL) MPI_Info_free(&info);
  }
  if (access >= 0) H5Pclose(access);
  if (file >= 0) H5Fclose(file);
  return all != 0;
}

/// Stops HDF5 from printing its error stack; mss reports one message instead.
inline void DisableHdf5Errors() {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}
} // namespace mss
