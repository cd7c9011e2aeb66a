// The contact force of one particle at the end of a step, found implicitly: the position y at which
//   y = u + dt^2 W f(y),
// u being where the particle would be without the contact force of the step, W its inverse mass
// (zero on a constrained coordinate) and f the penalty contact with friction of contact_law.hpp
// (given the friction state of the last accepted step). It is the particle's part of a backward
// Euler step of the contact force alone: as dt^2 k / m grows the particle is placed on the tool's
// surface instead of bouncing off a stiff spring, so the contact stiffness does not bound the
// step. Newton's method on the 3 unknowns, from u, with the contact law's whole derivative; a step that
// would leave the tool is halved (out of the tool the force is zero and the iteration would cycle).
// Pure function.
#pragma once

#include "model/contact_law.hpp"

namespace mss {

struct ImplicitContactResult {
  Eigen::Vector3d position = Eigen::Vector3d::Zero(); ///< y
  ContactResponse response;                           ///< at y
  int iterations = 0;
  bool converged = false;
};

/// Solves y = u + step_squared W f(y) for a particle at u inside the tool (gap < 0); tolerance:
/// on the size of the last Newton update (m).
inline ImplicitContactResult SolveImplicitContact(const ContactLaw &law, const ToolShape &shape,
                                                  const Eigen::Vector3d &center, const Eigen::Vector3d &u,
                                                  const Eigen::Vector3d &inverse_mass, double step_squared,
                                                  const ContactHistory &previous, double tolerance) {
  constexpr int largest_iterations = 30, largest_halvings = 40;
  const Eigen::Vector3d weight = step_squared * inverse_mass;
  const auto respond = [&](const Eigen::Vector3d &y) {
    return EvaluateContact(law, DistanceToTool(shape, center, y), y - center, previous);
  };
  ImplicitContactResult result;
  result.position = u;
  result.response = respond(u);
  for (int iteration = 0; iteration < largest_iterations; ++iteration) {
    const Eigen::Vector3d residual = result.position - u - weight.cwiseProduct(result.response.force);
    const Eigen::Matrix3d jacobian =
        Eigen::Matrix3d::Identity() +
        weight.asDiagonal() * (result.response.stiffness + result.response.unsymmetric);
    Eigen::Vector3d update = jacobian.partialPivLu().solve(residual);
    result.iterations = iteration + 1;
    for (int halving = 0; halving < largest_halvings; ++halving, update *= 0.5) {
      const Eigen::Vector3d trial = result.position - update;
      if (DistanceToTool(shape, center, trial).gap < 0) {
        result.position = trial;
        break;
      }
    }
    result.response = respond(result.position);
    if (update.norm() <= tolerance) {
      result.converged = true;
      break;
    }
  }
  return result;
}

} // namespace mss
