// Penalty contact of one particle with a rigid tool, with Coulomb friction by return mapping.
// Normal: f_n = k (-gap) n for gap < 0 (energy k gap^2 / 2). Friction: a tangential spring of
// stiffness k_t from the particle's stick point (its anchor, kept in the tool's frame), capped
// at mu |f_n|: below the cap the particle sticks, at the cap it slips and the anchor follows it.
// The stiffness returned is the Hessian of the normal energy (exact) plus the tangential spring's
// (sticking) or, slipping, the derivative of the sliding force at a fixed friction limit (the
// turning of its direction: symmetric); the derivative's rest, the limit growing with the normal
// force (mu k t n^T: not symmetric), is apart, for Newton matrices that need not be symmetric
// (LU). On a plane their sum is the exact derivative. Pure function.
#pragma once

#include "model/tool_geometry.hpp"

namespace mss {

struct ContactLaw {
  double normal_stiffness = 0;     ///< k (N/m)
  double tangential_stiffness = 0; ///< k_t (N/m)
  double friction = 0;             ///< mu
};

/// A particle's contact state that lasts from step to step (friction only): in contact, its
/// stick point; out of contact near the tool, where it was at the last accepted step (a contact
/// that starts during a step sticks from there), both relative to the tool's centre; farther, not
/// known (a contact starting from there sticks from where it starts).
struct ContactHistory {
  Eigen::Vector3d anchor = Eigen::Vector3d::Zero();
  bool active = false;
  bool known = false; ///< anchor holds a position (false: the particle's current one is taken)
};

struct ContactResponse {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();     ///< on the particle
  Eigen::Matrix3d stiffness = Eigen::Matrix3d::Zero(); ///< - d force / dx: its symmetric approximation
  /// - d force / dx = stiffness + unsymmetric (slipping: mu k t n^T, the limit mu k (-gap) along
  /// the slip direction t growing with the depth; zero otherwise)
  Eigen::Matrix3d unsymmetric = Eigen::Matrix3d::Zero();
  double normal_force = 0; ///< |f_n| >= 0
  bool slipping = false;
  ContactHistory history; ///< the state after this contact
};

/// The response of a particle at `relative` = x - tool centre, with distance `distance`
/// (gap < 0), given the state of the last accepted step.
inline ContactResponse EvaluateContact(const ContactLaw &law, const SurfaceDistance &distance,
                                       const Eigen::Vector3d &relative, const ContactHistory &previous) {
  ContactResponse response;
  const Eigen::Vector3d &n = distance.normal;
  const double k = law.normal_stiffness;
  response.normal_force = -k * distance.gap;
  response.force = response.normal_force * n;
  response.stiffness = k * (n * n.transpose() + distance.gap * distance.curvature);
  response.history.active = response.history.known = true;
  response.history.anchor = relative;
  if (law.friction <= 0) return response;
  const Eigen::Vector3d anchor = previous.known ? previous.anchor : relative;
  const Eigen::Matrix3d tangent = Eigen::Matrix3d::Identity() - n * n.transpose();
  const Eigen::Vector3d slip = tangent * (relative - anchor);
  const double kt = law.tangential_stiffness, limit = law.friction * response.normal_force;
  const double trial = kt * slip.norm();
  if (trial <= limit) { // stick
    response.force -= kt * slip;
    response.stiffness += kt * tangent;
    response.history.anchor = relative - slip;
    return response;
  }
  const Eigen::Vector3d direction = slip / slip.norm();
  response.slipping = true;
  response.force -= limit * direction;
  response.stiffness += (limit / slip.norm()) * (tangent - direction * direction.transpose());
  response.unsymmetric = -law.friction * k * direction * n.transpose();
  response.history.anchor = relative - (limit / kt) * direction;
  return response;
}

} // namespace mss
