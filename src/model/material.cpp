// Calibration of the hybrid mass-spring model: from (E, nu, rho, A) to spring stiffnesses and
// the volume-correction modulus (MODEL.md).
#include "model/material.hpp"

#include <cmath>
#include <sstream>

namespace mss {

namespace {
// A value as messages show it: "nan" whatever its sign bit.
std::string Text(double value) {
  if (std::isnan(value)) return "nan";
  std::ostringstream text;
  text << value;
  return text.str();
}
} // namespace

std::string ValidateMaterial(const Material &material) {
  std::ostringstream message;
  if (!(material.young_modulus > 0) || !std::isfinite(material.young_modulus))
    message << "material_E = " << Text(material.young_modulus)
            << " is invalid: Young's modulus must be > 0 (Pa)";
  else if (!(material.poisson_ratio > 0 && material.poisson_ratio < 0.5))
    message << "material_nu = " << Text(material.poisson_ratio)
            << " is invalid: Poisson's ratio must lie in the open interval ]0, 0.5[";
  else if (!(material.density > 0) || !std::isfinite(material.density))
    message << "material_density = " << Text(material.density) << " is invalid: density must be > 0 (kg/m^3)";
  else if (!(material.stiffness_ratio > 0) || !std::isfinite(material.stiffness_ratio))
    message << "material_A = " << Text(material.stiffness_ratio)
            << " is invalid: the stiffness ratio A = kc/kf must be > 0";
  return message.str();
}

const char *CalibrationName(Calibration calibration) {
  return calibration == Calibration::consistent ? "consistent" : "paper";
}

double SpringModulus(const Material &material) {
  if (material.calibration == Calibration::paper) return material.young_modulus;
  return 5.0 * material.young_modulus / (4.0 * (1.0 + material.poisson_ratio));
}

double VolumeModulus(const Material &material) {
  const double nu = material.poisson_ratio;
  return material.young_modulus * (4.0 * nu - 1.0) / (2.0 * (1.0 + nu) * (1.0 - 2.0 * nu));
}

double LameMu(const Material &material) {
  return material.young_modulus / (2.0 * (1.0 + material.poisson_ratio));
}

double LameLambda(const Material &material) {
  const double nu = material.poisson_ratio;
  return material.young_modulus * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
}

ElementConstants ComputeElementConstants(const Material &material, double spacing) {
  ElementConstants constants;
  const double l = spacing;
  const double a = material.stiffness_ratio;
  const double face = material.face_diagonals ? SpringModulus(material) * l / (10.0 / 3.0 * a + 2.5) : 0.0;
  const double inner = material.face_diagonals ? a * face : 0.3 * SpringModulus(material) * l;
  const double edge = material.face_diagonals ? (8.0 / 3.0 * a + 1.0) * face : 8.0 / 3.0 * inner;
  constants.spacing = l;
  constants.edge_stiffness = edge / 4.0;
  constants.face_stiffness = face / 2.0;
  constants.inner_stiffness = inner;
  constants.edge_length = l;
  constants.face_length = l * std::sqrt(2.0);
  constants.inner_length = l * std::sqrt(3.0);
  constants.rest_volume = l * l * l;
  constants.corner_mass = material.density * l * l * l / 8.0;
  constants.volume_modulus = material.volume_correction ? VolumeModulus(material) : 0.0;
  constants.has_volume_correction = constants.volume_modulus != 0.0;
  constants.volume_energy_scale = material.calibration == Calibration::consistent
                                      ? constants.volume_modulus / constants.rest_volume
                                      : constants.volume_modulus;
  return constants;
}

} // namespace mss
