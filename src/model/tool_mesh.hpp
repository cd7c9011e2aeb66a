// A triangulated surface of a tool at its centre, for the frames (ParaView shows the tools beside
// the body). Pure functions of the shape; a plane is drawn as a square of side `plane_size`.
#pragma once

#include "model/tool_description.hpp"

#include <cmath>
#include <cstdint>
#include <vector>

namespace mss {

struct SurfaceMesh {
  std::vector<double> points;          ///< x, y, z per point
  std::vector<std::int64_t> triangles; ///< three point indices per triangle
};

namespace tool_mesh_detail {
// Two unit vectors perpendicular to axis and to each other.
inline void Tangents(const Eigen::Vector3d &axis, Eigen::Vector3d &u, Eigen::Vector3d &v) {
  u = (std::abs(axis.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY())
          .cross(axis)
          .normalized();
  v = axis.cross(u);
}
// A latitude-longitude sphere of radius r around the axis, its two halves shifted by +-shift.
inline SurfaceMesh Sphere(const Eigen::Vector3d &center, const Eigen::Vector3d &axis, double r,
                          double shift) {
  constexpr int rings = 12, sectors = 24;
  const double pi = 3.14159265358979323846;
  Eigen::Vector3d u, v;
  Tangents(axis, u, v);
  SurfaceMesh mesh;
  for (int i = 0; i <= rings + 1; ++i) { // the equator twice: the ends of a capsule's cylinder
    const int row = i <= rings / 2 ? i : i - 1;
    const double polar = pi * row / rings, z = std::cos(polar), ring = std::sin(polar);
    for (int j = 0; j < sectors; ++j) {
      const double azimuth = 2 * pi * j / sectors;
      const Eigen::Vector3d p = center +
                                r * (z * axis + ring * (std::cos(azimuth) * u + std::sin(azimuth) * v)) +
                                (i <= rings / 2 ? shift : -shift) * axis;
      mesh.points.insert(mesh.points.end(), {p.x(), p.y(), p.z()});
    }
  }
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j < sectors; ++j) {
      const std::int64_t a = i * sectors + j, b = i * sectors + (j + 1) % sectors, c = a + sectors,
                         d = b + sectors;
      mesh.triangles.insert(mesh.triangles.end(), {a, c, b, b, c, d});
    }
  return mesh;
}
} // namespace tool_mesh_detail

inline SurfaceMesh ToolSurfaceMesh(const ToolShape &shape, const Eigen::Vector3d &center, double plane_size) {
  SurfaceMesh mesh;
  switch (shape.kind) {
  case ToolShapeKind::sphere:
    return tool_mesh_detail::Sphere(center, Eigen::Vector3d::UnitZ(), shape.radius, 0);
  case ToolShapeKind::capsule:
    return tool_mesh_detail::Sphere(center, shape.axis, shape.radius, 0.5 * shape.length);
  case ToolShapeKind::box:
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d sign((corner & 1) ? 1 : -1, (corner & 2) ? 1 : -1, (corner & 4) ? 1 : -1);
      const Eigen::Vector3d p = center + sign.cwiseProduct(shape.half_extents);
      mesh.points.insert(mesh.points.end(), {p.x(), p.y(), p.z()});
    }
    mesh.triangles = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                      2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
    return mesh;
  case ToolShapeKind::plane: {
    Eigen::Vector3d u, v;
    tool_mesh_detail::Tangents(shape.normal, u, v);
    for (const auto &[a, b] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
      const Eigen::Vector3d p = center + 0.5 * plane_size * (a * u + b * v);
      mesh.points.insert(mesh.points.end(), {p.x(), p.y(), p.z()});
    }
    mesh.triangles = {0, 1, 2, 0, 2, 3};
    return mesh;
  }
  }
  return mesh;
}

} // namespace mss
