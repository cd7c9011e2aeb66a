// What a scene says of a rigid tool: its shape, how it moves and how it touches the tissue. Plain
// data read from the options `tool_NAME_*` (io/tool_options.cpp); the geometry is in
// tool_geometry.hpp, the contact law in contact_law.hpp, the motion in tool_motion.hpp.
#pragma once

#include <Eigen/Dense>

#include <string>
#include <vector>

namespace mss {

enum class ToolShapeKind { sphere, capsule, box, plane };
inline const char *const tool_shape_values[] = {"sphere",        "capsule", "box",  "plane",
                                                "ToolShapeKind", "",        nullptr};

/// A rigid shape around its centre (a point of the plane). Tools translate; they do not rotate.
struct ToolShape {
  ToolShapeKind kind = ToolShapeKind::sphere;
  double radius = 0;                                      ///< sphere, capsule
  double length = 0;                                      ///< capsule: length of its axis segment
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();        ///< capsule (unit)
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero(); ///< box (axis-aligned)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();      ///< plane: unit, pointing out of the tool
};

enum class ToolMotionKind { fixed, velocity, path, displacement, input };
inline const char *ToolMotionName(ToolMotionKind kind) {
  static const char *names[] = {"fixed", "velocity", "path", "displacement", "input"};
  return names[(int)kind];
}

/// How the tool's centre moves: c(t) = start + velocity t; along a piecewise linear path (held at
/// its ends); start + f displacement with f the load fraction (static) or the ramp factor
/// (dynamic); or towards targets read from a socket (live_input.hpp).
struct ToolMotion {
  ToolMotionKind kind = ToolMotionKind::fixed;
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d displacement = Eigen::Vector3d::Zero();
  double ramp = 0;                          ///< displacement, dynamic: time over which it grows
  std::vector<double> path_times;           ///< increasing
  std::vector<Eigen::Vector3d> path_points; ///< one per time
  std::string input;                        ///< input: the socket path
  double input_rate = 1000;                 ///< input: samples per simulated second
  bool input_wait = true;                   ///< input: wait for a target at every sample (lockstep)
  double input_timeout = 10;                ///< input: wall seconds to wait for a client
};

struct ToolDescription {
  std::string name;
  ToolShape shape;
  ToolMotion motion;
  double friction = 0;  ///< Coulomb coefficient mu
  double stiffness = 0; ///< penalty stiffness (N/m); 0: the default (ToolContact)
  /// A blade: its axis segment (a capsule's) cuts the lattice along the cell faces it sweeps
  /// through; it exerts no contact force.
  bool cuts = false;
};

} // namespace mss
