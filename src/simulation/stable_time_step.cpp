// Element bound of the explicit stable time step.
#include "simulation/stable_time_step.hpp"

#include "model/element_topology.hpp"
#include "model/spring_element.hpp"
#include "model/volume_element.hpp"
#include "simulation/formulations/verlet_ts.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace mss {

double MaximumAngularFrequency(const std::vector<ElementConstants> &materials, bool with_volume,
                               double pressure) {
  double largest = 0;
  for (const ElementConstants &constants : materials)
    largest = std::max(largest, MaximumAngularFrequency(constants, with_volume, pressure));
  return largest;
}

double MaximumAngularFrequency(const ElementConstants &constants, bool with_volume, double pressure) {
  ElementVectors rest;
  for (int a = 0; a < corner_count; ++a)
    for (int axis = 0; axis < 3; ++axis)
      rest(axis, a) = constants.spacing * CornerOffset(a, axis);
  ElementHessian hessian = ElementHessian::Zero();
  AddSpringElementHessian(constants, rest, hessian);
  if (with_volume && constants.has_volume_correction) AddVolumeElementHessian(constants, rest, hessian);
  const auto largest = [&](const ElementHessian &matrix) {
    Eigen::SelfAdjointEigenSolver<ElementHessian> solver(matrix, Eigen::EigenvaluesOnly);
    return std::max(0.0, solver.eigenvalues().maxCoeff());
  };
  if (with_volume || pressure == 0) return std::sqrt(largest(hessian) / constants.corner_mass);
  // The pressure's geometric stiffness, with either sign (it may change during the run).
  const ElementHessian geometric = pressure * ElementVolumeSecondDerivatives(AveragedEdgeVectors(rest));
  return std::sqrt(std::max(largest(hessian + geometric), largest(hessian - geometric)) /
                   constants.corner_mass);
}

double ExplicitStabilityBound(const std::string &ts_type, const std::string &subtype) {
  if (ts_type == ts_type_verlet || ts_type == ts_type_implicit_volume) return 2.0;
  if (ts_type == "basicsymplectic") return subtype == "1" || subtype == "2" ? 2.0 : 1.0; // 3, 4: conservative
  if (ts_type == "rk") {
    if (subtype == "3" || subtype == "3bs") return std::sqrt(3.0);
    if (subtype == "4") return 2.0 * std::sqrt(2.0);
    if (subtype == "5f" || subtype == "5dp" || subtype == "5bs") return 2.5; // conservative
    return 0.0;
  }
  return 0.0;
}

} // namespace mss
