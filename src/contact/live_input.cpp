// The live loop's socket (live_input.hpp): a Unix datagram socket on rank 0.
#include "contact/live_input.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <sstream>

namespace mss {

LiveInput::~LiveInput() {
  if (socket_ >= 0) {
    close(socket_);
    unlink(path_.c_str());
  }
}

namespace {
// Binds a datagram socket at path (a stale socket file is replaced; any other file is refused).
std::string BindSocket(const std::string &path, int &descriptor) {
  sockaddr_un address{};
  if (path.size() >= sizeof(address.sun_path))
    return "the path is longer than " + std::to_string(sizeof(address.sun_path) - 1) + " characters";
  struct stat status;
  if (lstat(path.c_str(), &status) == 0) {
    if (!S_ISSOCK(status.st_mode)) return "a file that is not a socket is in the way";
    unlink(path.c_str());
  }
  descriptor = socket(AF_UNIX, SOCK_DGRAM, 0);
  if (descriptor < 0) return std::strerror(errno);
  address.sun_family = AF_UNIX;
  std::strncpy(address.sun_path, path.c_str(), sizeof(address.sun_path) - 1);
  if (bind(descriptor, (sockaddr *)&address, sizeof(address)) != 0) {
    const std::string error = std::strerror(errno);
    close(descriptor);
    descriptor = -1;
    return error;
  }
  return "";
}
} // namespace

PetscErrorCode LiveInput::Open(MPI_Comm comm, const std::string &path, double timeout, bool wait,
                               Eigen::Vector3d &target) {
  PetscFunctionBeginUser;
  comm_ = comm, path_ = path, timeout_ = timeout, wait_ = wait;
  PetscCallMPI(MPI_Comm_rank(comm, &rank_));
  std::string error;
  if (rank_ == 0) {
    error = BindSocket(path, socket_);
    if (error.empty() && !Receive(true, target, error) && error.empty())
      error = "no client sent a target within " + std::to_string(timeout) + " s";
  }
  int length = (int)error.size();
  PetscCallMPI(MPI_Bcast(&length, 1, MPI_INT, 0, comm));
  error.resize((size_t)length);
  PetscCallMPI(MPI_Bcast(error.data(), length, MPI_CHAR, 0, comm));
  PetscCheck(error.empty(), comm, PETSC_ERR_USER_INPUT,
             "tool input socket '%s': %s (give tool_NAME_input a path in a writable directory, start the "
             "client, e.g. runs/tools/tool_client.py, or raise tool_NAME_input_timeout)",
             path.c_str(), error.c_str());
  PetscCallMPI(MPI_Bcast(target.data(), 3, MPI_DOUBLE, 0, comm));
  last_sample_wall_ = MPI_Wtime();
  PetscFunctionReturn(PETSC_SUCCESS);
}

bool LiveInput::Receive(bool block, Eigen::Vector3d &target, std::string &error) {
  bool received = false;
  const double start = MPI_Wtime();
  for (;;) {
    pollfd descriptor{socket_, POLLIN, 0};
    const double left = block && !received ? timeout_ - (MPI_Wtime() - start) : 0;
    if (left < 0) return false;
    const int ready = poll(&descriptor, 1, (int)(left * 1000));
    if (ready <= 0) return received;
    char buffer[512];
    sockaddr_un sender{};
    socklen_t sender_length = sizeof(sender);
    const ssize_t bytes =
        recvfrom(socket_, buffer, sizeof(buffer) - 1, 0, (sockaddr *)&sender, &sender_length);
    if (bytes < 0) continue;
    buffer[bytes] = 0;
    std::istringstream line(buffer);
    Eigen::Vector3d value;
    double answered;
    if (!(line >> answered >> value[0] >> value[1] >> value[2]) || !value.allFinite()) {
      error = std::string("the client sent '") + buffer + "', not a target 'n x y z'";
      return false;
    }
    const std::string from = sender_length > sizeof(sa_family_t) ? sender.sun_path : "";
    if (has_client_ && from != client_) continue; // one client: the first one
    if (!from.empty()) client_ = from, has_client_ = true;
    if (wait_ && (long long)answered < sent_) continue; // an answer to an earlier state
    target = value, received = true;
  }
}

PetscErrorCode LiveInput::Exchange(double time, const Eigen::Vector3d &force, const Eigen::Vector3d &center,
                                   long long contacts, Eigen::Vector3d &target) {
  PetscFunctionBeginUser;
  std::string error;
  double waited = 0;
  if (rank_ == 0) {
    if (has_client_) {
      char text[256];
      const int length =
          std::snprintf(text, sizeof(text), "%.17g %.17g %.17g %.17g %.17g %.17g %.17g %lld\n", time,
                        force.x(), force.y(), force.z(), center.x(), center.y(), center.z(), contacts);
      sockaddr_un address{};
      address.sun_family = AF_UNIX;
      std::strncpy(address.sun_path, client_.c_str(), sizeof(address.sun_path) - 1);
      sendto(socket_, text, (size_t)length, MSG_DONTWAIT, (sockaddr *)&address, sizeof(address));
      ++sent_;
    }
    const double start = MPI_Wtime();
    if (!Receive(wait_, target, error) && wait_ && error.empty())
      error = "no target came within " + std::to_string(timeout_) +
              " s of the state at t = " + std::to_string(time);
    waited = MPI_Wtime() - start;
  }
  int length = (int)error.size();
  PetscCallMPI(MPI_Bcast(&length, 1, MPI_INT, 0, comm_));
  error.resize((size_t)length);
  PetscCallMPI(MPI_Bcast(error.data(), length, MPI_CHAR, 0, comm_));
  PetscCheck(error.empty(), comm_, PETSC_ERR_USER_INPUT, "tool input socket '%s': %s", path_.c_str(),
             error.c_str());
  PetscCallMPI(MPI_Bcast(target.data(), 3, MPI_DOUBLE, 0, comm_));
  const double now = MPI_Wtime();
  sample_seconds_.push_back(now - last_sample_wall_);
  wait_seconds_.push_back(waited);
  last_sample_wall_ = now;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode LiveInput::Close() {
  PetscFunctionBeginUser;
  if (rank_ == 0 && socket_ >= 0) {
    if (has_client_) {
      sockaddr_un address{};
      address.sun_family = AF_UNIX;
      std::strncpy(address.sun_path, client_.c_str(), sizeof(address.sun_path) - 1);
      sendto(socket_, "end\n", 4, MSG_DONTWAIT, (sockaddr *)&address, sizeof(address));
    }
    close(socket_);
    unlink(path_.c_str());
  }
  socket_ = -1;
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
