// Contact kernels: the contact law's stiffness plus its unsymmetric part is minus the derivative of
// its force (central finite differences) for sticking and sliding particles against a sphere and a
// plane; the implicit contact solve satisfies its equation and tends to the tool's surface as
// dt^2 k / m grows, keeping constrained coordinates fixed.
#include "model/implicit_contact.hpp"

#include <gtest/gtest.h>

namespace mss {
namespace {

ToolShape Sphere(double radius) {
  ToolShape shape;
  shape.kind = ToolShapeKind::sphere;
  shape.radius = radius;
  return shape;
}

ToolShape Plane() {
  ToolShape shape;
  shape.kind = ToolShapeKind::plane;
  shape.normal = Eigen::Vector3d::UnitZ();
  return shape;
}

Eigen::Vector3d ForceAt(const ContactLaw &law, const ToolShape &shape, const Eigen::Vector3d &center,
                        const Eigen::Vector3d &x, const ContactHistory &history) {
  return EvaluateContact(law, DistanceToTool(shape, center, x), x - center, history).force;
}

// - d force / dx by central differences.
Eigen::Matrix3d FiniteDifferenceStiffness(const ContactLaw &law, const ToolShape &shape,
                                          const Eigen::Vector3d &x, const ContactHistory &history) {
  const Eigen::Vector3d center = Eigen::Vector3d::Zero();
  const double step = 1e-7;
  Eigen::Matrix3d derivative;
  for (int c = 0; c < 3; ++c) {
    const Eigen::Vector3d dx = step * Eigen::Vector3d::Unit(c);
    derivative.col(c) =
        -(ForceAt(law, shape, center, x + dx, history) - ForceAt(law, shape, center, x - dx, history)) /
        (2 * step);
  }
  return derivative;
}

// The finite differences against stiffness + unsymmetric.
void ExpectDerivative(const ContactLaw &law, const ToolShape &shape, const Eigen::Vector3d &x,
                      const ContactHistory &history, bool slipping) {
  const ContactResponse response =
      EvaluateContact(law, DistanceToTool(shape, Eigen::Vector3d::Zero(), x), x, history);
  ASSERT_EQ(response.slipping, slipping);
  const Eigen::Matrix3d derivative = FiniteDifferenceStiffness(law, shape, x, history);
  const Eigen::Matrix3d whole = response.stiffness + response.unsymmetric;
  EXPECT_LT((whole - derivative).norm(), 1e-6 * derivative.norm()) << "whole\n"
                                                                   << whole << "\nfinite\n"
                                                                   << derivative;
  EXPECT_LT((response.stiffness - response.stiffness.transpose()).norm(), 1e-12 * whole.norm());
  if (slipping) { // the unsymmetric part is what makes the derivative unsymmetric
    EXPECT_GT((derivative - derivative.transpose()).norm(), 1e-3 * derivative.norm());
  }
}

TEST(ContactLaw, DerivativeOfFrictionlessSphere) {
  ExpectDerivative({100.0, 100.0, 0.0}, Sphere(0.01), Eigen::Vector3d(0.003, -0.002, 0.009), {}, false);
}

TEST(ContactLaw, DerivativeOfStickingAndSlidingOnAPlane) {
  ContactHistory history;
  history.known = true;
  history.anchor = Eigen::Vector3d(0.0, 0.0, 0.0);
  const ContactLaw law{100.0, 100.0, 0.5};
  // 1 mm deep: limit 0.05 N; 0.2 mm of slip (0.02 N) sticks, 2 mm (0.2 N) slides
  ExpectDerivative(law, Plane(), Eigen::Vector3d(0.0002, 0.0001, -0.001), history, false);
  ExpectDerivative(law, Plane(), Eigen::Vector3d(0.002, 0.001, -0.001), history, true);
}

TEST(ContactLaw, DerivativeOfSlidingOnASphere) {
  ContactHistory history;
  history.known = true;
  history.anchor = Eigen::Vector3d(0.0, 0.0, 0.0095);
  const Eigen::Vector3d x(0.003, 0.0, 0.009); // 0.5 mm deep, 3 mm from the anchor along the surface
  const ContactResponse response = EvaluateContact(
      {100.0, 100.0, 0.3}, DistanceToTool(Sphere(0.01), Eigen::Vector3d::Zero(), x), x, history);
  ASSERT_TRUE(response.slipping);
  // on a curved tool the tangent plane turns with x: the derivative is exact for a plane only, and
  // here within the part of the tangent's turning (order depth / radius)
  const Eigen::Matrix3d derivative = FiniteDifferenceStiffness({100.0, 100.0, 0.3}, Sphere(0.01), x, history);
  const Eigen::Matrix3d whole = response.stiffness + response.unsymmetric;
  EXPECT_LT((whole - derivative).norm(), (response.stiffness - derivative).norm());
}

TEST(ImplicitContact, SatisfiesItsEquation) {
  const ToolShape sphere = Sphere(0.01);
  const ContactLaw law{1e3, 1e3, 0.0};
  const Eigen::Vector3d u(0.002, 0.001, 0.008), inverse_mass = Eigen::Vector3d::Constant(1e4);
  const double step_squared = 1e-6; // dt^2 k / m = 10
  const ImplicitContactResult result =
      SolveImplicitContact(law, sphere, Eigen::Vector3d::Zero(), u, inverse_mass, step_squared, {}, 1e-15);
  ASSERT_TRUE(result.converged);
  EXPECT_LT(result.iterations, 6);
  const Eigen::Vector3d residual =
      result.position - u - step_squared * inverse_mass.cwiseProduct(result.response.force);
  EXPECT_LT(residual.norm(), 1e-14);
  // along the normal: the depth shrinks by 1 + dt^2 k / m
  const double depth_u = 0.01 - u.norm(), depth_y = 0.01 - result.position.norm();
  EXPECT_NEAR(depth_y, depth_u / 11.0, 1e-12);
}

TEST(ImplicitContact, StiffLimitIsTheSurfaceAndConstrainedCoordinatesStay) {
  const ContactLaw law{1e3, 1e3, 0.5};
  ContactHistory history;
  history.known = true;
  history.anchor = Eigen::Vector3d(0.0, 0.0, 0.0);
  const Eigen::Vector3d u(0.0005, 0.0, -0.002); // tangential offset below mu times the depth: sticks
  for (double ratio : {1e2, 1e4, 1e6}) {        // dt^2 k / m
    const Eigen::Vector3d inverse_mass(ratio / 1e3, 0.0, ratio / 1e3); // y constrained
    const ImplicitContactResult result =
        SolveImplicitContact(law, Plane(), Eigen::Vector3d::Zero(), u, inverse_mass, 1.0, history, 1e-15);
    ASSERT_TRUE(result.converged) << ratio;
    EXPECT_EQ(result.position.y(), u.y());
    EXPECT_LT(result.position.z(), 0.0); // still in contact
    EXPECT_NEAR(result.position.z(), -0.002 / (1 + ratio), 1e-15 + 1e-9 * 0.002);
    EXPECT_NEAR(result.position.x(), u.x() / (1 + ratio), 1e-15 + 1e-9 * 0.0005);
    EXPECT_FALSE(result.response.slipping);
  }
}

} // namespace
} // namespace mss
