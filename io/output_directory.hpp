// The run's output directory: created if needed, checked writable before any work, never
// holding an earlier run's results (summary, final state, frames, or checkpoints: a killed run's
// only recovery points) unless output_overwrite is set, and locked while a run writes into it
// (DIR/.mss-lock holds the pid and host of the run; a lock whose process is gone is stale and
// taken over, with the temporary files such a run left).
#pragma once

#include "common/petsc_compat.hpp"

#include <string>

namespace mss {

/// Collective. An unwritable directory, earlier results without overwrite, or a directory another
/// run is writing into (whatever overwrite says) is an input error. On success the run holds the
/// directory's lock.
/// created tells whether the directory did not exist before.
PetscErrorCode PrepareOutputDirectory(MPI_Comm comm, const std::string &directory, bool overwrite,
                                      bool *created = nullptr);

/// Gives the lock up (rank 0 removes it; no communication, so it may be called on any exit path);
/// with remove_if_empty, a directory left empty (a run refused before writing anything) goes too.
void ReleaseOutputDirectory(MPI_Comm comm, const std::string &directory, bool remove_if_empty = false);

/// Writes `text` to directory/name through a temporary file and a rename (rank 0 only).
bool WriteFileAtomically(const std::string &directory, const std::string &name, const std::string &text);

} // namespace mss
