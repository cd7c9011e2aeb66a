// The quiet PETSc error handler that keeps the first message for one clear line on stderr.
#include "common/errors.hpp"

namespace mss {

namespace {
std::string first_message;
PetscErrorCode first_code = 0;

PetscErrorCode RecordError(MPI_Comm, int line, const char *function, const char *file, PetscErrorCode code,
                           PetscErrorType type, const char *message, void *) {
  if (type == PETSC_ERROR_INITIAL && first_code == 0) {
    first_code = code;
    if (IsInputError(code))
      first_message = message ? message : "invalid input";
    else {
      const char *text = nullptr;
      PetscErrorMessage(code, &text, nullptr);
      first_message = std::string(text ? text : "error") +
                      (message && *message ? ": " + std::string(message) : "") + " (in " + function + " at " +
                      file + ":" + std::to_string(line) + ")";
    }
  }
  return code;
}
} // namespace

PetscErrorCode InstallErrorHandler() {
  return PetscPushErrorHandler(RecordError, nullptr);
}
const std::string &FirstErrorMessage() {
  return first_message;
}
PetscErrorCode FirstErrorCode() {
  return first_code;
}
bool IsInputError(PetscErrorCode code) {
  return code == PETSC_ERR_USER_INPUT || code == PETSC_ERR_USER || code == PETSC_ERR_FILE_OPEN ||
         code == PETSC_ERR_FILE_READ || code == PETSC_ERR_FILE_UNEXPECTED ||
         code == PETSC_ERR_ARG_OUTOFRANGE || code == PETSC_ERR_ARG_WRONG ||
         code == PETSC_ERR_ARG_UNKNOWN_TYPE || code == PETSC_ERR_FILE_WRITE;
}

} // namespace mss
