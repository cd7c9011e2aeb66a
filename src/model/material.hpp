// Material parameters of the hybrid mass-spring model and the per-element constants derived
// from them (MODEL.md): spring stiffness shares, volume-correction modulus, lumped masses.
// Pure C++, no MPI or PETSc.
#pragma once

#include <string>

namespace mss {

/// How the springs and the volume energy are calibrated.
enum class Calibration {
  consistent, ///< MODEL.md corrections 1 and 2: Es = 5E/(4(1+nu)), U = kappa/2 (V-V0)^2/V0
  paper       ///< the paper as printed: Es = E, U = kappa/2 (V-V0)^2
};

/// User-facing material description.
struct Material {
  double young_modulus = 20e3;  ///< E, Pa, > 0
  double poisson_ratio = 0.3;   ///< nu, in ]0, 0.5[
  double density = 1000.0;      ///< rho, kg/m^3, > 0
  double stiffness_ratio = 1.0; ///< A = kc/kf, > 0
  Calibration calibration = Calibration::consistent;
  bool volume_correction = true; ///< false: the classical mass-spring system (springs only)
  bool face_diagonals = true;    ///< false: edges and inner diagonals only (the paper's classical lattice)
};

/// Constants that one element needs, for a lattice spacing l.
struct ElementConstants {
  double spacing = 0;                 ///< l
  double edge_stiffness = 0;          ///< ke/4: an edge is shared by up to 4 elements
  double face_stiffness = 0;          ///< kf/2: a face diagonal is shared by up to 2 elements
  double inner_stiffness = 0;         ///< kc
  double edge_length = 0;             ///< l
  double face_length = 0;             ///< l sqrt(2)
  double inner_length = 0;            ///< l sqrt(3)
  double volume_modulus = 0;          ///< kappa = lambda - mu (may be negative for nu < 1/4)
  double rest_volume = 0;             ///< V0 = l^3
  double volume_energy_scale = 0;     ///< kappa / V0 (consistent) or kappa (paper): U = scale/2 (V-V0)^2
  double corner_mass = 0;             ///< rho l^3 / 8, the lumped mass one element gives each corner
  bool has_volume_correction = false; ///< false when switched off or when kappa == 0 (nu = 1/4)
};

/// Returns an empty string when the material is valid, else one message naming the bad value and
/// its allowed range.
std::string ValidateMaterial(const Material &material);

/// Name of a calibration as used in options and summaries.
const char *CalibrationName(Calibration calibration);

/// Spring modulus Es used to build the springs (MODEL.md correction 1, or E for the paper form).
double SpringModulus(const Material &material);

/// kappa = E (4 nu - 1) / (2 (1 + nu) (1 - 2 nu)).
double VolumeModulus(const Material &material);

/// Derives the element constants; the material must be valid and spacing > 0. Without face
/// diagonals the springs are the limit A -> infinity of MODEL.md's formulas: kf = 0,
/// kc = 3 Es l / 10, ke = 8 kc / 3 (still isotropic with lambda = mu = 2 Es / 5 for small strain,
/// but each cell keeps non-affine soft modes: the wrinkle instability of the paper's Fig. 2).
ElementConstants ComputeElementConstants(const Material &material, double spacing);

/// Lame moduli of the target isotropic material.
double LameMu(const Material &material);
double LameLambda(const Material &material);

} // namespace mss
