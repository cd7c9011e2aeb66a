// The run's output directory: created if needed, checked writable before any work, and never
// holding an earlier run's results unless output_overwrite is set.
#pragma once

#include "common/petsc_compat.hpp"

#include <string>

namespace mss {

/// Collective. An unwritable directory, or earlier results without overwrite, is an input error.
PetscErrorCode PrepareOutputDirectory(MPI_Comm comm, const std::string &directory, bool overwrite);

/// Writes `text` to directory/name through a temporary file and a rename (rank 0 only).
bool WriteFileAtomically(const std::string &directory, const std::string &name, const std::string &text);

} // namespace mss
