// Volume-correction term of one element (MODEL.md correction 2): the approximate volume
// V = x . (y cross z) from the averaged edge vectors, energy scale/2 (V - V0)^2, its forces and
// exact Hessian. No MPI, no PETSc.
#pragma once

#include "model/element_topology.hpp"
#include "model/element_types.hpp"
#include "model/material.hpp"

namespace mss {

/// Averaged edge vectors x, y, z (columns 0, 1, 2): each the mean of the element's 4 edges along
/// that axis.
inline Eigen::Matrix3d AveragedEdgeVectors(const ElementVectors &positions) {
  Eigen::Matrix3d edges = Eigen::Matrix3d::Zero();
  for (int corner = 0; corner < corner_count; ++corner)
    for (int axis = 0; axis < 3; ++axis)
      edges.col(axis) += 0.25 * CornerSide(corner, axis) * positions.col(corner);
  return edges;
}

/// Approximate element volume V = x . (y cross z).
inline double ElementVolume(const ElementVectors &positions) {
  const Eigen::Matrix3d edges = AveragedEdgeVectors(positions);
  return edges.col(0).dot(edges.col(1).cross(edges.col(2)));
}

/// dV/dP_a for every corner a (column a).
inline ElementVectors ElementVolumeGradient(const Eigen::Matrix3d &edges) {
  const Eigen::Vector3d y_cross_z = edges.col(1).cross(edges.col(2));
  const Eigen::Vector3d z_cross_x = edges.col(2).cross(edges.col(0));
  const Eigen::Vector3d x_cross_y = edges.col(0).cross(edges.col(1));
  ElementVectors gradient;
  for (int corner = 0; corner < corner_count; ++corner)
    gradient.col(corner) = 0.25 * (CornerSide(corner, 0) * y_cross_z + CornerSide(corner, 1) * z_cross_x +
                                   CornerSide(corner, 2) * x_cross_y);
  return gradient;
}

/// Volume-correction energy scale/2 (V - V0)^2.
inline double VolumeElementEnergy(const ElementConstants &constants, const ElementVectors &positions) {
  const double change = ElementVolume(positions) - constants.rest_volume;
  return 0.5 * constants.volume_energy_scale * change * change;
}

/// Adds the correction forces -scale (V - V0) dV/dP_a and returns the correction energy. When
/// volume is not null it receives V.
inline double AddVolumeElementForces(const ElementConstants &constants, const ElementVectors &positions,
                                     ElementVectors &forces, double *volume = nullptr) {
  const Eigen::Matrix3d edges = AveragedEdgeVectors(positions);
  const double current = edges.col(0).dot(edges.col(1).cross(edges.col(2)));
  if (volume) *volume = current;
  const double change = current - constants.rest_volume;
  forces.noalias() -= (constants.volume_energy_scale * change) * ElementVolumeGradient(edges);
  return 0.5 * constants.volume_energy_scale * change * change;
}

/// d2V: the second derivatives of the volume with respect to the corner positions (24 x 24),
/// linear in the averaged edge vectors.
inline ElementHessian ElementVolumeSecondDerivatives(const Eigen::Matrix3d &edges) {
  // Second derivatives of the triple product with respect to the edge vectors: for axes p != q,
  // d2V/(d e_p d e_q) = -[e_r]_x * sign, with (p, q, r) a permutation of (0, 1, 2).
  auto skew = [](const Eigen::Vector3d &v) {
    Eigen::Matrix3d m;
    m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
    return m;
  };
  Eigen::Matrix3d mixed[3][3];
  for (int p = 0; p < 3; ++p)
    mixed[p][p].setZero();
  mixed[0][1] = -skew(edges.col(2)); // d2V / dx dy, entry (alpha, beta) = eps_{alpha beta gamma} z_gamma
  mixed[1][2] = -skew(edges.col(0));
  mixed[2][0] = -skew(edges.col(1));
  mixed[1][0] = mixed[0][1].transpose();
  mixed[2][1] = mixed[1][2].transpose();
  mixed[0][2] = mixed[2][0].transpose();
  ElementHessian second;
  for (int a = 0; a < corner_count; ++a)
    for (int b = 0; b < corner_count; ++b) {
      Eigen::Matrix3d block = Eigen::Matrix3d::Zero();
      for (int p = 0; p < 3; ++p)
        for (int q = 0; q < 3; ++q)
          if (p != q) block += (CornerSide(a, p) * CornerSide(b, q) / 16.0) * mixed[p][q];
      second.block<3, 3>(3 * a, 3 * b) = block;
    }
  return second;
}

/// Adds the Hessian scale (gV gV^T + (V - V0) d2V) to hessian: exact, or with
/// positive_semidefinite its Gauss-Newton part scale gV gV^T alone (d2V is indefinite, so any
/// volume change would make the exact term indefinite).
inline void AddVolumeElementHessian(const ElementConstants &constants, const ElementVectors &positions,
                                    ElementHessian &hessian, bool positive_semidefinite = false) {
  const Eigen::Matrix3d edges = AveragedEdgeVectors(positions);
  const double change = edges.col(0).dot(edges.col(1).cross(edges.col(2))) - constants.rest_volume;
  const ElementVectors gradient = ElementVolumeGradient(edges);
  const Eigen::Map<const Eigen::Matrix<double, 24, 1>> g(gradient.data());
  if (positive_semidefinite) {
    hessian.noalias() += constants.volume_energy_scale * (g * g.transpose());
    return;
  }
  const ElementHessian second = ElementVolumeSecondDerivatives(edges);
  hessian.noalias() += constants.volume_energy_scale * (g * g.transpose() + change * second);
}

} // namespace mss
