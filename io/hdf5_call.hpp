// One error macro for HDF5 calls, of the same shape as PetscCall: a negative return becomes a
// PETSc error naming the call. HDF5's own error stack printing is switched off by DisableHdf5Errors.
#pragma once

#include "common/petsc_compat.hpp"

#include <hdf5.h>

#define Hdf5Call(call)                                                                                       \
  do {                                                                                                       \
    if ((call) < 0) SETERRQ(PETSC_COMM_SELF, PETSC_ERR_LIB, "HDF5 call failed: %s", #call);                  \
  } while (0)

namespace mss {
/// Stops HDF5 from printing its error stack; mss reports one message instead.
inline void DisableHdf5Errors() {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}
} // namespace mss
