// Gravity term of one element: each corner carries the lumped mass rho l^3 / 8 of this element.
// Energy -sum m g . x, constant forces m g, zero Hessian. No MPI, no PETSc.
#pragma once

#include "model/element_types.hpp"
#include "model/material.hpp"

namespace mss {

/// Adds m g to every corner and returns the potential energy -sum_a m g . x_a.
inline double AddGravityElementForces(const ElementConstants &constants, const Eigen::Vector3d &gravity,
                                      const ElementVectors &positions, ElementVectors &forces) {
  const Eigen::Vector3d weight = constants.corner_mass * gravity;
  forces.colwise() += weight;
  return -weight.dot(positions.rowwise().sum());
}

} // namespace mss
