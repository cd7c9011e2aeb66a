// Material validation and calibration constants (MODEL.md).
#include "model/material.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace mss {
namespace {

TEST(Material, RejectsOutOfRangeValuesNamingTheOption) {
  Material material;
  EXPECT_TRUE(ValidateMaterial(material).empty());
  for (double nu : {0.0, 0.5, -0.1, 0.7, double(NAN)}) {
    material = Material();
    material.poisson_ratio = nu;
    const std::string message = ValidateMaterial(material);
    EXPECT_NE(message.find("material_nu"), std::string::npos) << message;
    EXPECT_NE(message.find("]0, 0.5["), std::string::npos) << message;
  }
  material = Material();
  material.young_modulus = -1;
  EXPECT_NE(ValidateMaterial(material).find("material_E"), std::string::npos);
  material = Material();
  material.density = 0;
  EXPECT_NE(ValidateMaterial(material).find("material_density"), std::string::npos);
  material = Material();
  material.stiffness_ratio = 0;
  EXPECT_NE(ValidateMaterial(material).find("material_A"), std::string::npos);
}

TEST(Material, BulkSpringsGiveLameModuliTwoFifthsOfSpringModulus) {
  // Bulk lattice tensor of central springs per cell of volume l^3 (3 edges, 6 face and 4 inner
  // diagonals): C11 = (ke + 2 kf + 4/3 kc)/l, C12 = C44 = (kf + 4/3 kc)/l.
  for (double a : {0.3, 1.0, 4.0}) {
    Material material;
    material.young_modulus = 1234.0;
    material.poisson_ratio = 0.4;
    material.stiffness_ratio = a;
    const double l = 0.02;
    const ElementConstants c = ComputeElementConstants(material, l);
    const double ke = 4 * c.edge_stiffness, kf = 2 * c.face_stiffness, kc = c.inner_stiffness;
    const double c11 = (ke + 2 * kf + 4.0 / 3.0 * kc) / l, c12 = (kf + 4.0 / 3.0 * kc) / l;
    EXPECT_NEAR(c11, 3 * c12, 1e-9 * c11);          // isotropic: C11 = C12 + 2 C44
    EXPECT_NEAR(c12, LameMu(material), 1e-9 * c12); // consistent calibration: springs carry mu
    EXPECT_NEAR(c12 + c.volume_modulus, LameLambda(material), 1e-9 * c12);
  }
}

TEST(Material, PaperCalibrationUsesYoungsModulusAndUnscaledVolumeEnergy) {
  Material material;
  material.calibration = Calibration::paper;
  material.poisson_ratio = 0.25;
  EXPECT_DOUBLE_EQ(SpringModulus(material), material.young_modulus);
  material.poisson_ratio = 0.4;
  const ElementConstants c = ComputeElementConstants(material, 0.1);
  EXPECT_DOUBLE_EQ(c.volume_energy_scale, c.volume_modulus);
  material.calibration = Calibration::consistent;
  const ElementConstants d = ComputeElementConstants(material, 0.1);
  EXPECT_NEAR(d.volume_energy_scale, d.volume_modulus / 1e-3, 1e-9 * d.volume_energy_scale);
}

TEST(Material, CorrectionVanishesAtQuarterAndWhenSwitchedOff) {
  Material material;
  material.poisson_ratio = 0.25;
  EXPECT_FALSE(ComputeElementConstants(material, 1).has_volume_correction);
  material.poisson_ratio = 0.1;
  EXPECT_TRUE(ComputeElementConstants(material, 1).has_volume_correction);
  EXPECT_LT(ComputeElementConstants(material, 1).volume_modulus, 0);
  material.volume_correction = false;
  EXPECT_FALSE(ComputeElementConstants(material, 1).has_volume_correction);
}

TEST(Material, WithoutFaceDiagonalsIsTheLimitOfLargeA) {
  Material material;
  material.poisson_ratio = 0.45;
  material.face_diagonals = false;
  const ElementConstants limit = ComputeElementConstants(material, 0.01);
  EXPECT_EQ(limit.face_stiffness, 0.0);
  EXPECT_DOUBLE_EQ(limit.edge_stiffness * 4.0, 8.0 / 3.0 * limit.inner_stiffness);
  material.face_diagonals = true;
  material.stiffness_ratio = 1e9;
  const ElementConstants large = ComputeElementConstants(material, 0.01);
  EXPECT_NEAR(large.inner_stiffness, limit.inner_stiffness, 1e-8 * limit.inner_stiffness);
  EXPECT_NEAR(large.edge_stiffness, limit.edge_stiffness, 1e-8 * limit.edge_stiffness);
  EXPECT_DOUBLE_EQ(large.volume_modulus, limit.volume_modulus);
}

} // namespace
} // namespace mss
