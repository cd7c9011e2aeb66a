// Fixed-size Eigen types for one cubic element: 8 corners x 3 components.
#pragma once

#include <Eigen/Dense>

namespace mss {

/// Corner positions (or forces) of one element; column a is corner a.
using ElementVectors = Eigen::Matrix<double, 3, 8>;
/// Second derivative of an element energy with respect to its 24 coordinates, ordered
/// (x0, y0, z0, x1, ...), i.e. the column-major storage of ElementVectors.
using ElementHessian = Eigen::Matrix<double, 24, 24>;

} // namespace mss
