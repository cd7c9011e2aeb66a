// The batched hot-loop kernel (batched_forces.hpp) against the per-element kernels, on whichever
// SIMD path this file is compiled for: CTest builds it for the baseline, AVX2 and AVX-512
// (simd.* tests, run where the processor has the instructions).
#include "model/batched_forces.hpp"
#include "model/spring_element.hpp"
#include "model/volume_element.hpp"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace mss {
namespace {

const char *CompiledPath() {
#if defined(__AVX512F__)
  return "avx512";
#elif defined(__AVX2__)
  return "avx2";
#else
  return "baseline";
#endif
}

ElementConstants Constants(double nu) {
  Material material;
  material.poisson_ratio = nu;
  return ComputeElementConstants(material, 0.01);
}

// Positions of `particles` particles: the lattice point plus a random displacement.
std::vector<double> Jiggle(const std::vector<double> &rest, double amplitude, unsigned seed) {
  std::mt19937 generator(seed);
  std::uniform_real_distribution<double> uniform(-amplitude, amplitude);
  std::vector<double> positions = rest;
  for (double &x : positions)
    x += uniform(generator);
  return positions;
}

ElementVectors CellCorners(const std::vector<double> &positions, const int *corners) {
  ElementVectors element;
  for (int a = 0; a < corner_count; ++a)
    for (int d = 0; d < 3; ++d)
      element(d, a) = positions[3 * corners[a] + d];
  return element;
}

// Reference: every cell's own springs (one share each) and volume term, summed per particle.
std::vector<double> ReferenceForces(const ElementConstants &constants, const std::vector<double> &positions,
                                    const std::vector<int> &corners, int cells, double energies[2]) {
  std::vector<double> forces(positions.size(), 0.0);
  for (int c = 0; c < cells; ++c) {
    const ElementVectors element = CellCorners(positions, &corners[8 * c]);
    ElementVectors cell_forces = ElementVectors::Zero();
    energies[0] += AddSpringElementForces(constants, element, cell_forces);
    energies[1] += AddVolumeElementForces(constants, element, cell_forces);
    for (int a = 0; a < corner_count; ++a)
      for (int d = 0; d < 3; ++d)
        forces[3 * corners[8 * c + a] + d] += cell_forces(d, a);
  }
  return forces;
}

double RelativeDifference(const std::vector<double> &a, const std::vector<double> &b) {
  double difference = 0, scale = 0;
  for (size_t i = 0; i < a.size(); ++i)
    difference = std::max(difference, std::abs(a[i] - b[i])), scale = std::max(scale, std::abs(b[i]));
  return difference / scale;
}

// Multiplicity 1 for every spring of lanes first .. first + count - 1, in the kernel's layout
// (spring-major, cell_batch lanes per spring).
std::vector<unsigned char> AllSprings(int count, int first = 0) {
  std::vector<unsigned char> multiplicity(element_spring_count * cell_batch, 0);
  for (int s = 0; s < element_spring_count; ++s)
    for (int c = first; c < first + count; ++c)
      multiplicity[cell_batch * s + c] = 1;
  return multiplicity;
}

TEST(BatchedForces, InverseSquareRootsAreAccurate) {
  alignas(64) double squared[cell_batch], inverse[cell_batch];
  for (double base : {1e-8, 1e-4, 1.0, 3.7, 1e6})
    for (int repeat = 0; repeat < 4; ++repeat) {
      for (int c = 0; c < cell_batch; ++c)
        squared[c] = base * (1.0 + 0.37 * c + 0.11 * repeat);
      for (int h = 0; h < cell_batch; h += lane_width)
        StoreLanes(inverse + h, InverseSquareRoots(LoadLanes(squared + h)));
      for (int c = 0; c < cell_batch; ++c)
        EXPECT_NEAR(inverse[c] * std::sqrt(squared[c]), 1.0, 4e-15) << CompiledPath() << " at " << squared[c];
    }
}

// k (1 - L0 / L) from L^2 within 4e-15 of k max(1, L0 / L) (the scale's two terms), from far
// compressed to far stretched springs.
TEST(BatchedForces, SpringScalesAreAccurate) {
  const double rest = 0.01;
  alignas(64) double squared[cell_batch], scale[cell_batch];
  for (double stiffness : {1.0, 250.5, 3e7})
    for (double stretch : {1e-3, 0.5, 0.9, 0.999, 1.0, 1.0001, 1.1, 2.0, 10.0, 1e3}) {
      for (int c = 0; c < cell_batch; ++c) {
        const double length = rest * stretch * (1.0 + 1e-5 * c * c);
        squared[c] = length * length;
      }
      for (int h = 0; h < cell_batch; h += lane_width)
        StoreLanes(scale + h, SpringScaleOfSquared(LoadLanes(squared + h), Broadcast(stiffness), rest));
      for (int c = 0; c < cell_batch; ++c) {
        const long double length = std::sqrt((long double)squared[c]);
        const long double exact = stiffness * (1.0L - rest / length);
        const double bound = 4e-15 * stiffness * std::max(1.0, (double)(rest / length));
        EXPECT_NEAR(scale[c], (double)exact, bound) << CompiledPath() << " at L / L0 = " << length / rest;
      }
    }
}

// Separate cells (8 corners each, gathered layout), fewer than a batch and a full batch.
TEST(BatchedForces, GatheredBatchEqualsElementKernels) {
  for (double nu : {0.3, 0.4999})
    for (int count : {5, cell_batch}) {
      const ElementConstants constants = Constants(nu);
      std::vector<double> rest(3 * 8 * count);
      std::vector<int> corners(8 * count), cells(count);
      for (int c = 0; c < count; ++c) {
        cells[c] = c;
        for (int a = 0; a < corner_count; ++a) {
          corners[8 * c + a] = 8 * c + a;
          for (int d = 0; d < 3; ++d)
            rest[3 * (8 * c + a) + d] = 0.01 * (CornerOffset(a, d) + (d == 0 ? 3 * c : 0));
        }
      }
      const std::vector<double> positions = Jiggle(rest, 0.002, 7 + count);
      double expected_energy[2] = {0, 0}, energy[2] = {0, 0};
      const std::vector<double> expected =
          ReferenceForces(constants, positions, corners, count, expected_energy);
      std::vector<double> forces(positions.size(), 0.0);
      const std::vector<unsigned char> multiplicity = AllSprings(count);
      AddBatchForces<CellClass::boundary, true>(constants, positions.data(), corners.data(), cells.data(),
                                                count, multiplicity.data(), forces.data(), energy);
      EXPECT_LT(RelativeDifference(forces, expected), 1e-12) << CompiledPath() << ", nu = " << nu;
      EXPECT_NEAR(energy[0], expected_energy[0], 1e-12 * expected_energy[0]);
      EXPECT_NEAR(energy[1], expected_energy[1], 1e-12 * expected_energy[1] + 1e-30);
    }
}

// A row of 8 neighbouring cells along x whose corner rows are runs of 9 consecutive particles
// (the contiguous layout's vector loads and stores): all 8 cells the batch's own, or only the last
// `count` (the last batch of a run, whose first lanes belong to the batch before: their forces and
// energies must not count).
TEST(BatchedForces, ContiguousRowEqualsElementKernels) {
  for (int count : {cell_batch, 5, 1}) {
    const ElementConstants constants = Constants(0.45);
    const int row = cell_batch + 1, masked = cell_batch - count;
    std::vector<double> rest(3 * 4 * row);
    for (int r = 0; r < 4; ++r)
      for (int i = 0; i < row; ++i) {
        rest[3 * (r * row + i) + 0] = 0.01 * i;
        rest[3 * (r * row + i) + 1] = 0.01 * (r & 1);
        rest[3 * (r * row + i) + 2] = 0.01 * (r >> 1);
      }
    std::vector<int> corners(8 * cell_batch);
    for (int c = 0; c < cell_batch; ++c)
      for (int a = 0; a < corner_count; ++a)
        corners[8 * c + a] = (a >> 1) * row + (a & 1) + c;
    const std::vector<double> positions = Jiggle(rest, 0.002, 11);
    double expected_energy[2] = {0, 0}, energy[2] = {0, 0};
    const std::vector<double> expected =
        ReferenceForces(constants, positions, std::vector<int>(corners.begin() + 8 * masked, corners.end()),
                        count, expected_energy);
    std::vector<double> forces(positions.size(), 0.0);
    const std::vector<unsigned char> multiplicity = AllSprings(count, masked);
    const int first = 0;
    AddBatchForces<CellClass::boundary, true, int, BatchLayout::contiguous>(
        constants, positions.data(), corners.data(), &first, count, multiplicity.data(), forces.data(),
        energy);
    EXPECT_LT(RelativeDifference(forces, expected), 1e-12) << CompiledPath() << ", " << count << " cells";
    EXPECT_NEAR(energy[0], expected_energy[0], 1e-12 * expected_energy[0]) << count << " cells";
    EXPECT_NEAR(energy[1], expected_energy[1], 1e-12 * expected_energy[1] + 1e-30) << count << " cells";
  }
}

// A boundary batch evaluates only the springs its cells can own with its low faces: with the
// multiplicities of interior cells (4, 2, 1 on the springs an interior cell owns) and no low face
// it gives what the interior class gives.
TEST(BatchedForces, BoundaryBatchWithoutLowFacesEqualsInteriorBatch) {
  const ElementConstants constants = Constants(0.4999);
  const int row = cell_batch + 1;
  std::vector<double> rest(3 * 4 * row);
  for (int r = 0; r < 4; ++r)
    for (int i = 0; i < row; ++i)
      rest[3 * (r * row + i) + 0] = 0.01 * i, rest[3 * (r * row + i) + 1] = 0.01 * (r & 1),
                               rest[3 * (r * row + i) + 2] = 0.01 * (r >> 1);
  std::vector<int> corners(8 * cell_batch);
  for (int c = 0; c < cell_batch; ++c)
    for (int a = 0; a < corner_count; ++a)
      corners[8 * c + a] = (a >> 1) * row + (a & 1) + c;
  std::vector<unsigned char> multiplicity(element_spring_count * cell_batch, 0);
  constexpr unsigned char sharing[3] = {4, 2, 1};
  for (int s = 0; s < element_spring_count; ++s)
    for (int c = 0; c < cell_batch; ++c)
      if (OwnedByInteriorCell(element_springs[s]))
        multiplicity[cell_batch * s + c] = sharing[(int)element_springs[s].kind];
  const std::vector<double> positions = Jiggle(rest, 0.002, 13);
  std::vector<double> interior(positions.size(), 0.0), boundary(positions.size(), 0.0);
  double interior_energy[2] = {0, 0}, boundary_energy[2] = {0, 0};
  const int first = 0;
  AddBatchForces<CellClass::interior, true, int, BatchLayout::contiguous>(
      constants, positions.data(), corners.data(), &first, cell_batch, nullptr, interior.data(),
      interior_energy);
  AddBatchForces<CellClass::boundary, true, int, BatchLayout::contiguous, 0>(
      constants, positions.data(), corners.data(), &first, cell_batch, multiplicity.data(), boundary.data(),
      boundary_energy);
  EXPECT_LT(RelativeDifference(boundary, interior), 1e-14) << CompiledPath();
  EXPECT_NEAR(boundary_energy[0], interior_energy[0], 1e-14 * interior_energy[0]);
  EXPECT_NEAR(boundary_energy[1], interior_energy[1], 1e-14 * interior_energy[1] + 1e-30);
}

} // namespace
} // namespace mss
