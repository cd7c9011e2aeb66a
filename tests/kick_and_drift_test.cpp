// The Verlet pass (src/simulation/formulations/kick_and_drift.hpp): the baseline loop is the
// formula, coordinate by coordinate, and leaves the coordinates outside its range alone; the
// AVX-512 loop, where the processor has it, gives the same values bit for bit (no multiply-add
// contraction: an FMA would round differently).
#include "simulation/formulations/kick_and_drift.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

using namespace mss;

namespace {

struct PassArrays {
  std::vector<double> force, inverse_mass, velocity, position, midpoint;
  KickAndDriftArrays View(double step) {
    KickAndDriftArrays arrays;
    arrays.step = step, arrays.half = 0.5 * step;
    arrays.force = force.data(), arrays.inverse_mass = inverse_mass.data();
    arrays.velocity = velocity.data(), arrays.position = position.data(), arrays.midpoint = midpoint.data();
    return arrays;
  }
};

PassArrays RandomArrays(size_t n) {
  std::mt19937_64 generator(2026);
  std::uniform_real_distribution<double> value(-1.0, 1.0), mass(0.5, 2.0);
  PassArrays a;
  for (auto *v : {&a.force, &a.velocity, &a.position, &a.midpoint}) {
    v->resize(n);
    for (double &x : *v)
      x = value(generator);
  }
  a.inverse_mass.resize(n);
  for (double &x : a.inverse_mass)
    x = 1.0 / mass(generator);
  return a;
}

constexpr size_t count = 1003;
constexpr PetscInt begin = 5, end = 1000;
constexpr double step = 1.3e-3;

} // namespace

TEST(KickAndDrift, BaselineIsTheFormula) {
  PassArrays a = RandomArrays(count);
  const PassArrays before = a;
  KickAndDriftBaseline(begin, end, a.View(step));
  const double half = 0.5 * step;
  for (size_t q = 0; q < count; ++q) {
    if ((PetscInt)q < begin || (PetscInt)q >= end) {
      EXPECT_EQ(a.velocity[q], before.velocity[q]);
      EXPECT_EQ(a.position[q], before.position[q]);
      EXPECT_EQ(a.midpoint[q], before.midpoint[q]);
      continue;
    }
    // each product rounded before its sum, as the pass rounds (volatile: never fused)
    volatile double kick = step * before.force[q];
    volatile double scaled = kick * before.inverse_mass[q];
    const double velocity = before.velocity[q] + scaled;
    volatile double drift = half * velocity;
    const double position = before.midpoint[q] + drift;
    EXPECT_EQ(a.velocity[q], velocity);
    EXPECT_EQ(a.position[q], position);
    EXPECT_EQ(a.midpoint[q], position + drift);
  }
}

TEST(KickAndDrift, Avx512EqualsBaselineBitForBit) {
  if (BestSimdPath() != SimdPath::avx512) GTEST_SKIP() << "no AVX-512 on this processor";
  PassArrays baseline = RandomArrays(count), wide = baseline;
  KickAndDrift(SimdPath::baseline, end, baseline.View(step));
  KickAndDrift(SimdPath::avx512, end, wide.View(step));
  EXPECT_EQ(std::memcmp(baseline.velocity.data(), wide.velocity.data(), count * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(baseline.position.data(), wide.position.data(), count * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(baseline.midpoint.data(), wide.midpoint.data(), count * sizeof(double)), 0);
}
