// The signed distance from a point to a rigid tool's surface, with its gradient (the outward
// normal) and its Hessian (the surface's curvature), and the tool's bounding box. Pure functions
// of the shape and its centre; only points inside the tool (gap < 0) are in contact, so the
// distance need be exact only there and near the surface.
#pragma once

#include "model/tool_description.hpp"

#include <algorithm>
#include <cmath>

namespace mss {

struct SurfaceDistance {
  double gap = 0;                                      ///< < 0: inside the tool
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   ///< d gap / dx, unit, out of the tool
  Eigen::Matrix3d curvature = Eigen::Matrix3d::Zero(); ///< d2 gap / dx2
};

namespace tool_geometry_detail {
// Distance to a point (sphere, the capsule's caps): |r| - radius.
inline SurfaceDistance FromPoint(const Eigen::Vector3d &r, double radius) {
  SurfaceDistance d;
  const double length = r.norm();
  d.gap = length - radius;
  if (length > 1e-300 * (1 + radius)) {
    d.normal = r / length;
    d.curvature = (Eigen::Matrix3d::Identity() - d.normal * d.normal.transpose()) / length;
  }
  return d;
}
} // namespace tool_geometry_detail

inline SurfaceDistance SphereDistance(const ToolShape &shape, const Eigen::Vector3d &center,
                                      const Eigen::Vector3d &x) {
  return tool_geometry_detail::FromPoint(x - center, shape.radius);
}

// The segment centre +- length/2 axis, thickened by radius.
inline SurfaceDistance CapsuleDistance(const ToolShape &shape, const Eigen::Vector3d &center,
                                       const Eigen::Vector3d &x) {
  const Eigen::Vector3d r = x - center;
  const double along = r.dot(shape.axis), half = 0.5 * shape.length;
  if (std::abs(along) >= half)
    return tool_geometry_detail::FromPoint(r - std::copysign(half, along) * shape.axis, shape.radius);
  const Eigen::Vector3d radial = r - along * shape.axis;
  SurfaceDistance d = tool_geometry_detail::FromPoint(radial, shape.radius);
  d.curvature -= shape.axis * shape.axis.transpose() / std::max(radial.norm(), 1e-300);
  return d;
}

// Axis-aligned box: inside, the nearest face; outside, the distance to the box (flat faces have
// no curvature; only points inside are in contact).
inline SurfaceDistance BoxDistance(const ToolShape &shape, const Eigen::Vector3d &center,
                                   const Eigen::Vector3d &x) {
  const Eigen::Vector3d r = x - center;
  const Eigen::Vector3d q = r.cwiseAbs() - shape.half_extents;
  SurfaceDistance d;
  if ((q.array() <= 0).all()) {
    int axis = 0;
    q.maxCoeff(&axis);
    d.gap = q[axis];
    d.normal = Eigen::Vector3d::Unit(axis) * (r[axis] < 0 ? -1.0 : 1.0);
    return d;
  }
  const Eigen::Vector3d outside = q.cwiseMax(0.0).cwiseProduct(r.cwiseSign());
  d.gap = outside.norm();
  d.normal = outside / d.gap;
  return d;
}

// The half-space behind a point of the plane.
inline SurfaceDistance PlaneDistance(const ToolShape &shape, const Eigen::Vector3d &center,
                                     const Eigen::Vector3d &x) {
  SurfaceDistance d;
  d.gap = (x - center).dot(shape.normal);
  d.normal = shape.normal;
  return d;
}

inline SurfaceDistance DistanceToTool(const ToolShape &shape, const Eigen::Vector3d &center,
                                      const Eigen::Vector3d &x) {
  switch (shape.kind) {
  case ToolShapeKind::sphere:
    return SphereDistance(shape, center, x);
  case ToolShapeKind::capsule:
    return CapsuleDistance(shape, center, x);
  case ToolShapeKind::box:
    return BoxDistance(shape, center, x);
  case ToolShapeKind::plane:
    return PlaneDistance(shape, center, x);
  }
  return {};
}

/// An axis-aligned box around the tool (a plane: unbounded along its tangents and behind it).
struct BoundingBox {
  Eigen::Vector3d lower, upper;
  bool Overlaps(const BoundingBox &other) const {
    return (lower.array() <= other.upper.array()).all() && (other.lower.array() <= upper.array()).all();
  }
  bool Contains(const Eigen::Vector3d &point) const {
    return (lower.array() <= point.array()).all() && (point.array() <= upper.array()).all();
  }
  /// The box grown by margin on every side.
  BoundingBox Grown(double margin) const { return {lower.array() - margin, upper.array() + margin}; }
};

inline BoundingBox ToolBoundingBox(const ToolShape &shape, const Eigen::Vector3d &center) {
  const double infinity = std::numeric_limits<double>::infinity();
  Eigen::Vector3d extent = Eigen::Vector3d::Zero();
  switch (shape.kind) {
  case ToolShapeKind::sphere:
    extent.setConstant(shape.radius);
    break;
  case ToolShapeKind::capsule:
    extent = 0.5 * shape.length * shape.axis.cwiseAbs().array() + shape.radius;
    break;
  case ToolShapeKind::box:
    extent = shape.half_extents;
    break;
  case ToolShapeKind::plane: {
    BoundingBox box{Eigen::Vector3d::Constant(-infinity), Eigen::Vector3d::Constant(infinity)};
    for (int d = 0; d < 3; ++d) // an axis-aligned plane bounds the side it occupies
      if (std::abs(shape.normal[d]) == 1.0) (shape.normal[d] > 0 ? box.upper[d] : box.lower[d]) = center[d];
    return box;
  }
  }
  return {center - extent, center + extent};
}

} // namespace mss
