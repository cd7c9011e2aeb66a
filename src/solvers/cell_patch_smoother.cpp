// Additive Schwarz over cell patches: dense inverses of the patch blocks.
#include "solvers/cell_patch_smoother.hpp"

#include <Eigen/Dense>

namespace mss {

void CellPatchSmoother::SetPatches(std::vector<PetscInt> offsets, std::vector<PetscInt> indices) {
  offsets_ = std::move(offsets);
  indices_ = std::move(indices);
  inverse_offsets_.assign(offsets_.size(), 0);
  for (std::size_t p = 0; p + 1 < offsets_.size(); ++p) {
    const std::size_t size = (std::size_t)(offsets_[p + 1] - offsets_[p]);
    inverse_offsets_[p + 1] = inverse_offsets_[p] + size * size;
  }
  inverses_.assign(inverse_offsets_.back(), 0.0);
}

namespace {

constexpr int full_patch = 24; // an interior cell: 8 corners, 3 free coordinates each

/// Inverse of a symmetric block: Cholesky when it is positive definite (the usual case), else
/// LDL^T (the exact Hessian of a compressed state can be indefinite). False if singular.
template <typename Matrix> bool InvertSymmetric(const Matrix &block, Matrix &inverse) {
  const Eigen::LLT<Matrix> cholesky(block);
  if (cholesky.info() == Eigen::Success) {
    inverse = cholesky.solve(Matrix::Identity(block.rows(), block.cols()));
    return true;
  }
  const Eigen::LDLT<Matrix> factor(block);
  if (factor.info() != Eigen::Success || factor.vectorD().cwiseAbs().minCoeff() == 0.0) return false;
  inverse = factor.solve(Matrix::Identity(block.rows(), block.cols()));
  return true;
}

/// Copies the patch block of the CSR matrix into block (zeroed, size x size); position[row] is
/// the row's place in the patch or -1.
template <typename Matrix>
void GatherBlock(const PetscInt *patch, PetscInt size, const PetscInt *row_start, const PetscInt *columns,
                 const PetscScalar *values, const std::vector<PetscInt> &position, Matrix &block) {
  block.setZero(size, size);
  for (PetscInt a = 0; a < size; ++a)
    for (PetscInt entry = row_start[patch[a]]; entry < row_start[patch[a] + 1]; ++entry) {
      const PetscInt b = position[columns[entry]];
      if (b >= 0) block(a, b) = values[entry];
    }
}

} // namespace

PetscInt CellPatchSmoother::Factor(PetscInt rows, const PetscInt *row_start, const PetscInt *columns,
                                   const PetscScalar *values) {
  std::vector<PetscInt> position(rows, -1); // row -> place in the current patch
  Eigen::MatrixXd block, inverse;
  Eigen::Matrix<double, full_patch, full_patch> full_block, full_inverse;
  for (PetscInt p = 0; p < PatchCount(); ++p) {
    const PetscInt *patch = indices_.data() + offsets_[p];
    const PetscInt size = offsets_[p + 1] - offsets_[p];
    float *stored = inverses_.data() + inverse_offsets_[p];
    for (PetscInt a = 0; a < size; ++a)
      position[patch[a]] = a;
    bool invertible;
    if (size == full_patch) { // fixed size: unrolled by the compiler
      GatherBlock(patch, size, row_start, columns, values, position, full_block);
      invertible = InvertSymmetric(full_block, full_inverse);
      Eigen::Map<Eigen::Matrix<float, full_patch, full_patch>> target(stored);
      target = (0.5 * (full_inverse + full_inverse.transpose())).cast<float>();
    } else {
      GatherBlock(patch, size, row_start, columns, values, position, block);
      invertible = InvertSymmetric(block, inverse);
      if (invertible) {
        Eigen::Map<Eigen::MatrixXf> target(stored, size, size);
        target = (0.5 * (inverse + inverse.transpose())).cast<float>();
      }
    }
    for (PetscInt a = 0; a < size; ++a)
      position[patch[a]] = -1;
    if (!invertible) return p;
  }
  return -1;
}

void CellPatchSmoother::Apply(const PetscScalar *residual, PetscScalar *result) const {
  constexpr int full = full_patch;
  Eigen::Matrix<double, full, 1> full_local, full_correction;
  Eigen::VectorXd local, correction;
  for (PetscInt p = 0; p < PatchCount(); ++p) {
    const PetscInt *patch = indices_.data() + offsets_[p];
    const PetscInt size = offsets_[p + 1] - offsets_[p];
    const float *inverse = inverses_.data() + inverse_offsets_[p];
    if (size == full) { // fixed size: unrolled by the compiler
      for (int a = 0; a < full; ++a)
        full_local[a] = residual[patch[a]];
      full_correction.noalias() =
          Eigen::Map<const Eigen::Matrix<float, full, full>>(inverse).cast<double>() * full_local;
      for (int a = 0; a < full; ++a)
        result[patch[a]] += full_correction[a];
      continue;
    }
    local.resize(size);
    for (PetscInt a = 0; a < size; ++a)
      local[a] = residual[patch[a]];
    correction.noalias() = Eigen::Map<const Eigen::MatrixXf>(inverse, size, size).cast<double>() * local;
    for (PetscInt a = 0; a < size; ++a)
      result[patch[a]] += correction[a];
  }
}

} // namespace mss
