// Error discipline of mss: every fallible function returns PetscErrorCode and is called through
// PetscCall; user errors are PetscCheck(..., PETSC_ERR_USER_INPUT, "what to change"). The error
// handler installed here keeps the first message instead of printing a traceback, so that main
// can print one clear line on stderr and exit non-zero.
#pragma once

#include "common/petsc_compat.hpp"

#include <string>

namespace mss {

/// Exit codes of the mss program.
enum ExitCode {
  exit_success = 0,
  exit_internal_error = 1, ///< a bug or a library failure
  exit_input_error = 2,    ///< bad input: an option, a file, a directory
  exit_run_failed = 3,     ///< the run stopped: blow-up, inverted cell, solver failure
  exit_interrupted = 4,    ///< SIGTERM/SIGUSR1: a checkpoint was written, the run can be restarted
};

/// Replaces PETSc's traceback handler by one that records the first error message.
PetscErrorCode InstallErrorHandler();
/// The first error message recorded since InstallErrorHandler, with its code.
const std::string &FirstErrorMessage();
PetscErrorCode FirstErrorCode();
/// Whether the first error is the user's (bad input), not a library or program failure.
bool IsInputError(PetscErrorCode code);

} // namespace mss
