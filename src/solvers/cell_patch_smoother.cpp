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

PetscInt CellPatchSmoother::Factor(PetscInt rows, const PetscInt *row_start, const PetscInt *columns,
                                   const PetscScalar *values) {
  std::vector<PetscInt> position(rows, -1); // row -> place in the current patch
  Eigen::MatrixXd block;
  for (PetscInt p = 0; p < PatchCount(); ++p) {
    const PetscInt *patch = indices_.data() + offsets_[p];
    const PetscInt size = offsets_[p + 1] - offsets_[p];
    for (PetscInt a = 0; a < size; ++a)
      position[patch[a]] = a;
    block.setZero(size, size);
    for (PetscInt a = 0; a < size; ++a)
      for (PetscInt entry = row_start[patch[a]]; entry < row_start[patch[a] + 1]; ++entry) {
        const PetscInt b = position[columns[entry]];
        if (b >= 0) block(a, b) = values[entry];
      }
    for (PetscInt a = 0; a < size; ++a)
      position[patch[a]] = -1;
    // symmetric, possibly indefinite (the exact Hessian of a compressed state): LDL^T
    const Eigen::LDLT<Eigen::MatrixXd> factor(block);
    if (factor.info() != Eigen::Success || factor.vectorD().cwiseAbs().minCoeff() == 0.0) return p;
    const Eigen::MatrixXd inverse = factor.solve(Eigen::MatrixXd::Identity(size, size));
    Eigen::Map<Eigen::MatrixXf>(inverses_.data() + inverse_offsets_[p], size, size) =
        (0.5 * (inverse + inverse.transpose())).cast<float>();
  }
  return -1;
}

void CellPatchSmoother::Apply(const PetscScalar *residual, PetscScalar *result) const {
  constexpr int full = 24; // an interior cell: 8 corners, 3 free coordinates each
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
