// The cell-patch and line-patch Schwarz smoothers (solvers/cell_patch_smoother.hpp,
// solvers/line_patch_smoother.hpp) against dense linear algebra.
#include "solvers/cell_patch_smoother.hpp"
#include "solvers/line_patch_smoother.hpp"

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace mss {
namespace {

struct Csr {
  std::vector<PetscInt> row_start{0}, columns;
  std::vector<PetscScalar> values;
};

Csr ToCsr(const Eigen::MatrixXd &matrix) {
  Csr csr;
  for (Eigen::Index i = 0; i < matrix.rows(); ++i) {
    for (Eigen::Index j = 0; j < matrix.cols(); ++j)
      if (matrix(i, j) != 0) csr.columns.push_back((PetscInt)j), csr.values.push_back(matrix(i, j));
    csr.row_start.push_back((PetscInt)csr.columns.size());
  }
  return csr;
}

// z = sum_p R_p^T (R_p A R_p^T)^-1 R_p r, densely.
Eigen::VectorXd DenseSchwarz(const Eigen::MatrixXd &matrix, const std::vector<std::vector<PetscInt>> &patches,
                             const Eigen::VectorXd &residual) {
  Eigen::VectorXd result = Eigen::VectorXd::Zero(residual.size());
  for (const std::vector<PetscInt> &patch : patches) {
    const Eigen::Index size = (Eigen::Index)patch.size();
    Eigen::MatrixXd block(size, size);
    Eigen::VectorXd local(size);
    for (Eigen::Index a = 0; a < size; ++a) {
      local[a] = residual[patch[a]];
      for (Eigen::Index b = 0; b < size; ++b)
        block(a, b) = matrix(patch[a], patch[b]);
    }
    const Eigen::VectorXd correction = block.fullPivLu().solve(local);
    for (Eigen::Index a = 0; a < size; ++a)
      result[patch[a]] += correction[a];
  }
  return result;
}

// count rows first, first + step, ...
std::vector<PetscInt> Range(PetscInt first, PetscInt count, PetscInt step) {
  std::vector<PetscInt> rows;
  for (PetscInt i = 0; i < count; ++i)
    rows.push_back(first + step * i);
  return rows;
}

void Flatten(const std::vector<std::vector<PetscInt>> &patches, std::vector<PetscInt> &offsets,
             std::vector<PetscInt> &indices) {
  offsets.assign(1, 0);
  indices.clear();
  for (const std::vector<PetscInt> &patch : patches) {
    indices.insert(indices.end(), patch.begin(), patch.end());
    offsets.push_back((PetscInt)indices.size());
  }
}

void SetPatches(CellPatchSmoother &smoother, const std::vector<std::vector<PetscInt>> &patches) {
  std::vector<PetscInt> offsets, indices;
  Flatten(patches, offsets, indices);
  smoother.SetPatches(offsets, indices);
}

void SetLines(LinePatchSmoother &smoother, const std::vector<std::vector<PetscInt>> &lines) {
  std::vector<PetscInt> offsets, indices;
  Flatten(lines, offsets, indices);
  smoother.SetLines(offsets, indices);
}

// Overlapping patches of 24 rows (the unrolled path) and of other sizes, on a sparse symmetric
// matrix: positive definite, and indefinite (LDL^T path).
TEST(CellPatchSmoother, EqualsDenseAdditiveSchwarz) {
  const int rows = 60;
  std::mt19937 generator(11);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  Eigen::MatrixXd sparse = Eigen::MatrixXd::Zero(rows, rows);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < rows; ++j)
      if (std::abs(i - j) <= 4 || (i + j) % 17 == 0) sparse(i, j) = uniform(generator);
  const std::vector<std::vector<PetscInt>> patches = {
      Range(0, 24, 2), Range(20, 24, 1), {1, 3, 5, 59}, {58}, {7, 30, 31, 32, 33, 50, 51, 52, 53, 54, 55}};
  Eigen::VectorXd residual(rows);
  for (int i = 0; i < rows; ++i)
    residual[i] = uniform(generator);
  for (const double shift : {2.0 * rows, -0.3}) { // positive definite; indefinite
    const Eigen::MatrixXd matrix =
        sparse * sparse.transpose() + shift * Eigen::MatrixXd::Identity(rows, rows);
    const Csr csr = ToCsr(matrix);
    CellPatchSmoother smoother;
    SetPatches(smoother, patches);
    ASSERT_EQ(smoother.Factor(rows, csr.row_start.data(), csr.columns.data(), csr.values.data()), -1);
    std::vector<PetscScalar> result(rows, 0.0);
    smoother.Apply(residual.data(), result.data());
    const Eigen::VectorXd expected = DenseSchwarz(matrix, patches, residual);
    const double error =
        (Eigen::Map<Eigen::VectorXd>(result.data(), rows) - expected).norm() / expected.norm();
    EXPECT_LT(error, 1e-5) << "shift " << shift; // single-precision inverses
  }
}

TEST(CellPatchSmoother, ReportsSingularPatch) {
  Eigen::MatrixXd matrix = Eigen::MatrixXd::Identity(4, 4);
  matrix(2, 2) = 0; // a zero row and column
  const Csr csr = ToCsr(matrix);
  CellPatchSmoother smoother;
  SetPatches(smoother, {{0, 1}, {1, 2, 3}});
  EXPECT_EQ(smoother.Factor(4, csr.row_start.data(), csr.columns.data(), csr.values.data()), 1);
}

// Lines on a matrix whose couplings along each line reach at most the half bandwidth (5), as
// lattice lines do, with other couplings off the lines: banded LDL^T against dense solves, positive
// definite and indefinite.
TEST(LinePatchSmoother, EqualsDenseAdditiveSchwarz) {
  const int rows = 48;
  std::mt19937 generator(5);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  // two interleaved lines of 24 rows (even and odd rows, in order), and a third on rows 10..30
  const std::vector<std::vector<PetscInt>> lines = {Range(0, 24, 2), Range(1, 24, 2), Range(10, 21, 1)};
  Eigen::MatrixXd sparse = Eigen::MatrixXd::Zero(rows, rows);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j <= i; ++j)
      if (i - j <= 5 && (i - j) % 2 == 0) sparse(i, j) = sparse(j, i) = uniform(generator);
  Eigen::VectorXd residual(rows);
  for (int i = 0; i < rows; ++i)
    residual[i] = uniform(generator);
  for (const double shift : {6.0, -0.2}) { // positive definite; indefinite
    const Eigen::MatrixXd matrix = sparse + shift * Eigen::MatrixXd::Identity(rows, rows);
    const Csr csr = ToCsr(matrix);
    LinePatchSmoother smoother;
    SetLines(smoother, lines);
    ASSERT_EQ(smoother.Factor(rows, csr.row_start.data(), csr.columns.data(), csr.values.data()), -1);
    std::vector<PetscScalar> result(rows, 1.0); // Apply adds
    smoother.Apply(residual.data(), result.data());
    const Eigen::VectorXd expected = DenseSchwarz(matrix, lines, residual);
    const double error =
        ((Eigen::Map<Eigen::VectorXd>(result.data(), rows).array() - 1.0).matrix() - expected).norm() /
        expected.norm();
    EXPECT_LT(error, 1e-12) << "shift " << shift;
  }
}

TEST(LinePatchSmoother, ReportsSingularLine) {
  Eigen::MatrixXd matrix = Eigen::MatrixXd::Identity(6, 6);
  matrix(4, 4) = 0; // a zero row and column
  const Csr csr = ToCsr(matrix);
  LinePatchSmoother smoother;
  SetLines(smoother, {{0, 1, 2}, {3, 4, 5}});
  EXPECT_EQ(smoother.Factor(6, csr.row_start.data(), csr.columns.data(), csr.values.data()), 1);
}

} // namespace
} // namespace mss
