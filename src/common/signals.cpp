// Stop requests by signal.
#include "common/signals.hpp"

#include <csignal>

namespace mss {

namespace {
volatile std::sig_atomic_t received_signal = 0;
extern "C" void OnStopSignal(int number) {
  received_signal = number;
}
} // namespace

void InstallStopSignalHandlers() {
  struct sigaction action = {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGUSR1, &action, nullptr);
}

PetscErrorCode StopRequested(MPI_Comm comm, bool *requested) {
  PetscFunctionBeginUser;
  int local = received_signal, any = 0;
  PetscCallMPI(MPI_Allreduce(&local, &any, 1, MPI_INT, MPI_MAX, comm));
  *requested = any != 0;
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
