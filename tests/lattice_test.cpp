// Lattice ids, shapes and input validation.
#include "lattice/lattice.hpp"

#include <gtest/gtest.h>

namespace mss {
namespace {

TEST(Lattice, NaturalIdsRoundTrip) {
  const Lattice lattice = Lattice::Box({3, 4, 5}, 0.1);
  EXPECT_TRUE(lattice.Validate().empty());
  EXPECT_EQ(lattice.CellCount(), 60);
  EXPECT_EQ(lattice.ParticleId(1, 2, 3), 1 + 4 * (2 + 5 * 3));
  const auto index = lattice.ParticleIndex(lattice.ParticleId(3, 4, 5));
  EXPECT_EQ(index[0], 3);
  EXPECT_EQ(index[1], 4);
  EXPECT_EQ(index[2], 5);
  const auto cell = lattice.CellIndex(lattice.CellId(2, 3, 4));
  EXPECT_EQ(cell[0], 2);
  EXPECT_EQ(cell[2], 4);
  EXPECT_EQ(lattice.LowestAdjacentCell(0, 0, 0), 0);
  EXPECT_EQ(lattice.LowestAdjacentCell(3, 4, 5), lattice.CellId(2, 3, 4));
}

TEST(Lattice, ShapesSelectInscribedCells) {
  const Lattice sphere = Lattice::Shape(LatticeShape::sphere, {10, 10, 10}, 1.0);
  EXPECT_GT(sphere.CellCount(), 400); // 4/3 pi 5^3 = 524
  EXPECT_LT(sphere.CellCount(), 600);
  EXPECT_FALSE(sphere.CellExists(0, 0, 0));
  EXPECT_TRUE(sphere.CellExists(5, 5, 5));
  const Lattice cylinder = Lattice::Shape(LatticeShape::cylinder, {10, 10, 4}, 1.0);
  EXPECT_TRUE(cylinder.CellExists(5, 5, 0));
  EXPECT_FALSE(cylinder.CellExists(0, 0, 3));
}

TEST(Lattice, RejectsBadInput) {
  EXPECT_NE(Lattice::Box({0, 4, 5}, 0.1).Validate().find("lattice_cells"), std::string::npos);
  EXPECT_NE(Lattice::Box({2, 2, 2}, -1).Validate().find("lattice_spacing"), std::string::npos);
  EXPECT_NE(Lattice::Masked({2, 2, 2}, 1, std::vector<std::uint8_t>(7, 1)).Validate().find("mask"),
            std::string::npos);
  EXPECT_NE(Lattice::Masked({2, 2, 2}, 1, std::vector<std::uint8_t>(8, 2)).Validate().find("0 (no cell)"),
            std::string::npos);
  EXPECT_NE(Lattice::Masked({2, 2, 2}, 1, std::vector<std::uint8_t>(8, 0)).Validate().find("no cells"),
            std::string::npos);
}

} // namespace
} // namespace mss
