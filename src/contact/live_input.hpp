// The live loop of a tool: rank 0 binds a Unix datagram socket at tool_NAME_input and, at every
// sample (tool_NAME_input_rate per simulated second), sends the client the tool's state and takes
// the client's newest target position, which every rank receives. Protocol (one ASCII line per
// datagram, numbers in SI units):
//   client -> mss:  "n x y z"                               the target of the tool's centre, n
//                                                            the number of states received so far
//   mss -> client:  "t fx fy fz cx cy cz contacts"           time, force of the body on the tool,
//                                                            centre, particles in contact
//                   "end"                                    the run is over
// mss waits for the client's first datagram (its address; datagrams from other addresses are
// ignored) at t = 0; with input_wait (the
// default) it also waits for the answer to every state it sends (the target with n equal to
// the states sent; older ones are dropped: a reproducible run), else it uses the newest target
// that has arrived. Waiting longer than input_timeout
// wall seconds is an error naming the socket. The tool moves from its position at a sample to
// the target in a straight line over one sample interval.
#pragma once

#include "common/petsc_compat.hpp"

#include <Eigen/Dense>

#include <string>
#include <vector>

namespace mss {

class LiveInput {
public:
  LiveInput() = default;
  LiveInput(const LiveInput &) = delete;
  LiveInput &operator=(const LiveInput &) = delete;
  ~LiveInput();

  /// Binds the socket (rank 0) and waits for the client's first target. Collective.
  PetscErrorCode Open(MPI_Comm comm, const std::string &path, double timeout, bool wait,
                      Eigen::Vector3d &target);
  /// Sends the state (rank 0) and receives the next target, the same on every rank. Collective.
  PetscErrorCode Exchange(double time, const Eigen::Vector3d &force, const Eigen::Vector3d &center,
                          long long contacts, Eigen::Vector3d &target);
  /// Sends "end" and removes the socket file. Collective.
  PetscErrorCode Close();

  /// Wall seconds between consecutive samples, and the part of them spent waiting for the client.
  const std::vector<double> &SampleSeconds() const { return sample_seconds_; }
  const std::vector<double> &WaitSeconds() const { return wait_seconds_; }

private:
  /// Rank 0: the newest datagram (waiting up to the timeout when `block`); false when none came.
  bool Receive(bool block, Eigen::Vector3d &target, std::string &error);
  long long sent_ = 0; ///< states sent

  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, socket_ = -1;
  std::string path_;
  double timeout_ = 10;
  bool wait_ = true, has_client_ = false;
  std::string client_; ///< the client's socket path
  double last_sample_wall_ = 0;
  std::vector<double> sample_seconds_, wait_seconds_;
};

} // namespace mss
