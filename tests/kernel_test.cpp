// Element kernels: forces are minus the energy gradient and the Hessian is the derivative of
// the forces (central finite differences on randomly deformed elements), for the spring and
// the volume-correction terms at several Poisson ratios and both calibrations.
#include "model/gravity_element.hpp"
#include "model/spring_element.hpp"
#include "model/volume_element.hpp"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <random>

namespace mss {
namespace {

ElementVectors RestElement(double spacing) {
  ElementVectors positions;
  for (int a = 0; a < corner_count; ++a)
    for (int axis = 0; axis < 3; ++axis)
      positions(axis, a) = spacing * CornerOffset(a, axis);
  return positions;
}

ElementVectors DeformedElement(double spacing, double amplitude, unsigned seed) {
  std::mt19937 generator(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  Eigen::Matrix3d gradient = Eigen::Matrix3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      gradient(r, c) += 0.5 * amplitude * uniform(generator);
  ElementVectors positions = gradient * RestElement(spacing);
  for (int a = 0; a < corner_count; ++a)
    for (int axis = 0; axis < 3; ++axis)
      positions(axis, a) += amplitude * spacing * uniform(generator);
  return positions;
}

enum class Term { springs, volume };

double Energy(Term term, const ElementConstants &constants, const ElementVectors &positions) {
  return term == Term::springs ? SpringElementEnergy(constants, positions)
                               : VolumeElementEnergy(constants, positions);
}

ElementVectors Forces(Term term, const ElementConstants &constants, const ElementVectors &positions,
                      double &energy) {
  ElementVectors forces = ElementVectors::Zero();
  energy = term == Term::springs ? AddSpringElementForces(constants, positions, forces)
                                 : AddVolumeElementForces(constants, positions, forces);
  return forces;
}

ElementHessian Hessian(Term term, const ElementConstants &constants, const ElementVectors &positions) {
  ElementHessian hessian = ElementHessian::Zero();
  if (term == Term::springs)
    AddSpringElementHessian(constants, positions, hessian);
  else
    AddVolumeElementHessian(constants, positions, hessian);
  return hessian;
}

struct KernelCase {
  double poisson_ratio;
  Calibration calibration;
  double spacing;
};

class KernelDerivatives : public ::testing::TestWithParam<KernelCase> {};

TEST_P(KernelDerivatives, ForcesAndHessianMatchFiniteDifferences) {
  const KernelCase parameters = GetParam();
  Material material;
  material.young_modulus = 20e3;
  material.poisson_ratio = parameters.poisson_ratio;
  material.calibration = parameters.calibration;
  ElementConstants constants = ComputeElementConstants(material, parameters.spacing);
  for (Term term : {Term::springs, Term::volume}) {
    if (term == Term::volume && constants.volume_energy_scale == 0) {
      // nu = 1/4: the correction vanishes; still check the kernel with a unit modulus.
      constants.volume_modulus = 1e4;
      constants.volume_energy_scale = 1e4 / constants.rest_volume;
    }
    for (unsigned seed = 1; seed <= 5; ++seed) {
      const ElementVectors positions = DeformedElement(parameters.spacing, 0.15, seed);
      double energy;
      const ElementVectors forces = Forces(term, constants, positions, energy);
      EXPECT_NEAR(energy, Energy(term, constants, positions), 1e-14 * std::abs(energy));
      const ElementHessian hessian = Hessian(term, constants, positions);
      const double step = 1e-6 * parameters.spacing;
      const double force_scale = forces.cwiseAbs().maxCoeff();
      const double hessian_scale = hessian.cwiseAbs().maxCoeff();
      ASSERT_GT(force_scale, 0);
      ElementHessian difference_hessian;
      for (int a = 0; a < corner_count; ++a)
        for (int axis = 0; axis < 3; ++axis) {
          ElementVectors plus = positions, minus = positions;
          plus(axis, a) += step;
          minus(axis, a) -= step;
          const double gradient =
              (Energy(term, constants, plus) - Energy(term, constants, minus)) / (2 * step);
          EXPECT_NEAR(-gradient, forces(axis, a), 1e-6 * force_scale)
              << "term " << int(term) << " seed " << seed << " corner " << a << " axis " << axis;
          double unused;
          const ElementVectors derivative =
              (Forces(term, constants, plus, unused) - Forces(term, constants, minus, unused)) / (2 * step);
          difference_hessian.col(3 * a + axis) =
              -Eigen::Map<const Eigen::Matrix<double, 24, 1>>(derivative.data());
        }
      EXPECT_LT((difference_hessian - hessian).cwiseAbs().maxCoeff(), 1e-6 * hessian_scale)
          << "term " << int(term) << " seed " << seed;
      EXPECT_LT((hessian - hessian.transpose()).cwiseAbs().maxCoeff(), 1e-12 * hessian_scale);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(PoissonRatios, KernelDerivatives,
                         ::testing::Values(KernelCase{0.05, Calibration::consistent, 1.0},
                                           KernelCase{0.25, Calibration::consistent, 0.01},
                                           KernelCase{0.45, Calibration::consistent, 0.002},
                                           KernelCase{0.4999, Calibration::consistent, 1.0},
                                           KernelCase{0.4999, Calibration::paper, 0.01},
                                           KernelCase{0.3, Calibration::paper, 1.0}));

// The positive semidefinite Newton matrix (-jacobian positive): on compressed elements the exact
// Hessian of springs plus volume term is indefinite at nu = 0.4999, the positive part is not; at
// rest both agree.
TEST(HessianKernel, PositivePartIsSemidefiniteAndExactAtRest) {
  Material material;
  material.poisson_ratio = 0.4999;
  const double spacing = 0.01;
  const ElementConstants constants = ComputeElementConstants(material, spacing);
  auto hessian = [&](const ElementVectors &positions, bool positive) {
    ElementHessian result = ElementHessian::Zero();
    AddSpringElementHessian(constants, positions, result, positive);
    AddVolumeElementHessian(constants, positions, result, positive);
    return result;
  };
  auto smallest_eigenvalue = [](const ElementHessian &matrix) {
    return Eigen::SelfAdjointEigenSolver<ElementHessian>(matrix).eigenvalues().minCoeff();
  };
  const ElementVectors rest = RestElement(spacing);
  const double scale = hessian(rest, false).cwiseAbs().maxCoeff();
  EXPECT_LT((hessian(rest, true) - hessian(rest, false)).cwiseAbs().maxCoeff(), 1e-14 * scale);
  int indefinite = 0;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    const ElementVectors compressed = 0.95 * DeformedElement(spacing, 0.1, seed);
    const ElementHessian exact = hessian(compressed, false), positive = hessian(compressed, true);
    indefinite += smallest_eigenvalue(exact) < -1e-8 * scale;
    EXPECT_GT(smallest_eigenvalue(positive), -1e-10 * scale) << "seed " << seed;
  }
  EXPECT_GT(indefinite, 0) << "the compressed cases should include an indefinite exact Hessian";
}

TEST(VolumeKernel, AffineDeformationGivesDeterminant) {
  const double spacing = 0.01;
  Eigen::Matrix3d gradient;
  gradient << 1.1, 0.2, -0.1, 0.05, 0.9, 0.3, 0.0, -0.2, 1.2;
  const ElementVectors positions = gradient * RestElement(spacing);
  EXPECT_NEAR(ElementVolume(positions), gradient.determinant() * spacing * spacing * spacing, 1e-18);
  EXPECT_NEAR(ElementVolume(RestElement(spacing)), spacing * spacing * spacing, 1e-20);
}

TEST(VolumeKernel, RestStateHasNoForce) {
  Material material;
  material.poisson_ratio = 0.4999;
  const ElementConstants constants = ComputeElementConstants(material, 0.5);
  ElementVectors forces = ElementVectors::Zero();
  AddSpringElementForces(constants, RestElement(0.5), forces);
  AddVolumeElementForces(constants, RestElement(0.5), forces);
  EXPECT_LT(forces.cwiseAbs().maxCoeff(), 1e-9);
}

TEST(GravityKernel, ForceIsWeightAndEnergyIsPotential) {
  Material material;
  const ElementConstants constants = ComputeElementConstants(material, 0.1);
  const Eigen::Vector3d gravity(0, 0, -9.81);
  ElementVectors forces = ElementVectors::Zero();
  const double energy = AddGravityElementForces(constants, gravity, RestElement(0.1), forces);
  EXPECT_NEAR(forces.row(2).sum(), -9.81 * material.density * 1e-3, 1e-12);
  // centre of mass at z = 0.05: U = m g h
  EXPECT_NEAR(energy, 9.81 * material.density * 1e-3 * 0.05, 1e-12);
}

} // namespace
} // namespace mss
