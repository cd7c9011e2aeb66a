// Spring term of one element: the 28 springs (12 edges, 12 face diagonals, 4 inner diagonals)
// with their per-element stiffness shares. Energy, forces and exact Hessian. No MPI, no PETSc.
#pragma once

#include "model/element_topology.hpp"
#include "model/element_types.hpp"
#include "model/material.hpp"

#include <algorithm>
#include <cmath>

namespace mss {

namespace detail {
inline void SpringParameters(const ElementConstants &constants, SpringKind kind, double &stiffness,
                             double &rest_length) {
  switch (kind) {
  case SpringKind::edge:
    stiffness = constants.edge_stiffness, rest_length = constants.edge_length;
    break;
  case SpringKind::face_diagonal:
    stiffness = constants.face_stiffness, rest_length = constants.face_length;
    break;
  default:
    stiffness = constants.inner_stiffness, rest_length = constants.inner_length;
    break;
  }
}
} // namespace detail

/// Elastic energy sum k/2 (L - L0)^2 of the element's springs.
inline double SpringElementEnergy(const ElementConstants &constants, const ElementVectors &positions) {
  double energy = 0;
  for (const ElementSpring &spring : element_springs) {
    double stiffness, rest_length;
    detail::SpringParameters(constants, spring.kind, stiffness, rest_length);
    const double stretch = (positions.col(spring.second) - positions.col(spring.first)).norm() - rest_length;
    energy += 0.5 * stiffness * stretch * stretch;
  }
  return energy;
}

/// Adds the spring forces (minus the energy gradient) to forces and returns the spring energy.
inline double AddSpringElementForces(const ElementConstants &constants, const ElementVectors &positions,
                                     ElementVectors &forces) {
  double energy = 0;
  for (const ElementSpring &spring : element_springs) {
    double stiffness, rest_length;
    detail::SpringParameters(constants, spring.kind, stiffness, rest_length);
    const Eigen::Vector3d delta = positions.col(spring.second) - positions.col(spring.first);
    const double length = delta.norm();
    const double stretch = length - rest_length;
    energy += 0.5 * stiffness * stretch * stretch;
    const Eigen::Vector3d force = (stiffness * stretch / length) * delta; // pulls second towards first
    forces.col(spring.first) += force;
    forces.col(spring.second) -= force;
  }
  return energy;
}

/// Adds the spring Hessian k (n n^T + (1 - L0/L)(I - n n^T)) of every spring to hessian: exact, or
/// with positive_semidefinite the transverse factor clamped at max(0, 1 - L0/L), so that a
/// compressed spring adds no negative curvature (a positive semidefinite Newton matrix).
inline void AddSpringElementHessian(const ElementConstants &constants, const ElementVectors &positions,
                                    ElementHessian &hessian, bool positive_semidefinite = false) {
  for (const ElementSpring &spring : element_springs) {
    double stiffness, rest_length;
    detail::SpringParameters(constants, spring.kind, stiffness, rest_length);
    const Eigen::Vector3d delta = positions.col(spring.second) - positions.col(spring.first);
    const double length = delta.norm();
    const Eigen::Vector3d direction = delta / length;
    const Eigen::Matrix3d axial = direction * direction.transpose();
    const double transverse =
        positive_semidefinite ? std::max(0.0, 1.0 - rest_length / length) : 1.0 - rest_length / length;
    const Eigen::Matrix3d block = stiffness * (axial + transverse * (Eigen::Matrix3d::Identity() - axial));
    const int a = 3 * spring.first, b = 3 * spring.second;
    hessian.block<3, 3>(a, a) += block;
    hessian.block<3, 3>(b, b) += block;
    hessian.block<3, 3>(a, b) -= block;
    hessian.block<3, 3>(b, a) -= block;
  }
}

} // namespace mss
