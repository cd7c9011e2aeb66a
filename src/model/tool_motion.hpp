// Where a tool's centre is: a pure function of its motion and the time (dynamic) or the load
// fraction (static). Live input (motion kind input) is moved by the contact term itself.
#pragma once

#include "model/tool_description.hpp"

#include <algorithm>

namespace mss {

/// The centre of a tool at `time` (dynamic) or at load fraction `load` (static).
inline Eigen::Vector3d ToolCenter(const ToolMotion &motion, double time, double load, bool statics) {
  switch (motion.kind) {
  case ToolMotionKind::fixed:
  case ToolMotionKind::input:
    return motion.start;
  case ToolMotionKind::velocity:
    return motion.start + time * motion.velocity;
  case ToolMotionKind::displacement: {
    const double factor =
        statics ? load : (motion.ramp > 0 ? std::min(1.0, std::max(0.0, time) / motion.ramp) : 1.0);
    return motion.start + factor * motion.displacement;
  }
  case ToolMotionKind::path: {
    const std::vector<double> &t = motion.path_times;
    const std::vector<Eigen::Vector3d> &p = motion.path_points;
    if (time <= t.front()) return p.front();
    if (time >= t.back()) return p.back();
    const size_t n = (size_t)(std::upper_bound(t.begin(), t.end(), time) - t.begin());
    const double w = (time - t[n - 1]) / (t[n] - t[n - 1]);
    return (1 - w) * p[n - 1] + w * p[n];
  }
  }
  return motion.start;
}

/// Whether the tool moves in a dynamic run after `time` (the energy of the body then need not
/// stay bounded).
inline bool ToolMovesAfter(const ToolMotion &motion, double time) {
  switch (motion.kind) {
  case ToolMotionKind::fixed:
    return false;
  case ToolMotionKind::velocity:
    return motion.velocity.squaredNorm() > 0;
  case ToolMotionKind::displacement:
    return motion.ramp > time;
  case ToolMotionKind::path:
    return motion.path_times.back() > time;
  case ToolMotionKind::input:
    return true;
  }
  return true;
}

} // namespace mss
