// Additive Schwarz over lattice lines: banded LDL^T of the line blocks.
#include "solvers/line_patch_smoother.hpp"

#include <algorithm>
#include <cmath>

namespace mss {

namespace {
constexpr int width = LinePatchSmoother::half_bandwidth;
constexpr int stride = width + 1;
} // namespace

void LinePatchSmoother::SetLines(std::vector<PetscInt> offsets, std::vector<PetscInt> indices) {
  offsets_ = std::move(offsets);
  indices_ = std::move(indices);
  factors_.assign(indices_.size() * stride, 0.0);
}

PetscInt LinePatchSmoother::Factor(PetscInt rows, const PetscInt *row_start, const PetscInt *columns,
                                   const PetscScalar *values) {
  std::vector<PetscInt> position(rows, -1); // row -> place on the current line
  for (PetscInt l = 0; l < LineCount(); ++l) {
    const PetscInt *line = indices_.data() + offsets_[l];
    const PetscInt size = offsets_[l + 1] - offsets_[l];
    double *band = factors_.data() + (std::size_t)offsets_[l] * stride; // band(i, k) = A(i, i - k)
    std::fill(band, band + (std::size_t)size * stride, 0.0);
    for (PetscInt a = 0; a < size; ++a)
      position[line[a]] = a;
    double scale = 0;
    for (PetscInt a = 0; a < size; ++a)
      for (PetscInt entry = row_start[line[a]]; entry < row_start[line[a] + 1]; ++entry) {
        const PetscInt b = position[columns[entry]];
        if (b < 0 || b > a || a - b > width) continue;
        band[a * stride + (a - b)] = values[entry];
        if (a == b) scale = std::max(scale, std::abs(values[entry]));
      }
    for (PetscInt a = 0; a < size; ++a)
      position[line[a]] = -1;
    // LDL^T in place: band(i, 0) <- D_i, band(i, k) <- L(i, i - k)
    for (PetscInt i = 0; i < size; ++i) {
      double *row = band + i * stride;
      for (PetscInt j = std::max<PetscInt>(0, i - width); j < i; ++j) {
        const double *other = band + j * stride;
        double sum = row[i - j];
        for (PetscInt k = std::max<PetscInt>(0, i - width); k < j; ++k)
          sum -= row[i - k] * band[k * stride] * other[j - k];
        row[i - j] = sum / other[0];
      }
      double pivot = row[0];
      for (PetscInt k = std::max<PetscInt>(0, i - width); k < i; ++k)
        pivot -= row[i - k] * row[i - k] * band[k * stride];
      if (!(std::abs(pivot) > 1e-13 * scale)) return l;
      row[0] = pivot;
    }
  }
  return -1;
}

void LinePatchSmoother::Apply(const PetscScalar *residual, PetscScalar *result) const {
  std::vector<double> local;
  for (PetscInt l = 0; l < LineCount(); ++l) {
    const PetscInt *line = indices_.data() + offsets_[l];
    const PetscInt size = offsets_[l + 1] - offsets_[l];
    const double *band = factors_.data() + (std::size_t)offsets_[l] * stride;
    local.resize((std::size_t)size);
    for (PetscInt i = 0; i < size; ++i) { // L y = r
      double sum = residual[line[i]];
      for (PetscInt k = std::max<PetscInt>(0, i - width); k < i; ++k)
        sum -= band[i * stride + (i - k)] * local[(std::size_t)k];
      local[(std::size_t)i] = sum;
    }
    for (PetscInt i = 0; i < size; ++i) // D z = y
      local[(std::size_t)i] /= band[i * stride];
    for (PetscInt i = size - 1; i >= 0; --i) { // L^T x = z
      double sum = local[(std::size_t)i];
      for (PetscInt k = i + 1; k <= std::min<PetscInt>(size - 1, i + width); ++k)
        sum -= band[k * stride + (k - i)] * local[(std::size_t)k];
      local[(std::size_t)i] = sum;
    }
    for (PetscInt i = 0; i < size; ++i)
      result[line[i]] += local[(std::size_t)i];
  }
}

} // namespace mss
