// Additive Schwarz over lattice lines: banded LDL^T of the line blocks, lines of equal length
// interleaved in groups.
#include "solvers/line_patch_smoother.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace mss {

namespace {
constexpr int width = LinePatchSmoother::half_bandwidth;
constexpr int stride = width + 1;
} // namespace

void LinePatchSmoother::SetLines(const std::vector<PetscInt> &offsets, const std::vector<PetscInt> &indices) {
  line_count_ = (PetscInt)offsets.size() - 1;
  std::vector<PetscInt> order((std::size_t)line_count_);
  std::iota(order.begin(), order.end(), 0);
  const auto size = [&](PetscInt l) { return offsets[(std::size_t)l + 1] - offsets[(std::size_t)l]; };
  std::stable_sort(order.begin(), order.end(), [&](PetscInt a, PetscInt b) { return size(a) < size(b); });
  groups_.clear();
  rows_.clear();
  line_of_.clear();
  for (std::size_t next = 0; next < order.size();) {
    Group group{size(order[next]), rows_.size(), (PetscInt)line_of_.size(), 0};
    rows_.resize(rows_.size() + (std::size_t)group.size * lanes, -1);
    for (; group.count < lanes && next < order.size() && size(order[next]) == group.size;
         ++group.count, ++next) {
      const PetscInt line = order[next];
      for (PetscInt i = 0; i < group.size; ++i)
        rows_[group.start + (std::size_t)i * lanes + (std::size_t)group.count] =
            indices[(std::size_t)(offsets[(std::size_t)line] + i)];
      line_of_.push_back(line);
    }
    line_of_.resize(line_of_.size() + (std::size_t)(lanes - group.count), -1);
    groups_.push_back(group);
  }
  factors_.assign(rows_.size() * stride, 0.0);
}

PetscInt LinePatchSmoother::Factor(PetscInt rows, const PetscInt *row_start, const PetscInt *columns,
                                   const PetscScalar *values) {
  std::vector<PetscInt> position(rows, -1); // row -> place on the current line
  std::vector<double> band;                 // band[i * stride + k] = A(i, i - k), then the factor
  PetscInt singular = -1;
  for (std::size_t g = 0; g < groups_.size(); ++g) {
    const Group &group = groups_[g];
    const PetscInt size = group.size;
    for (int lane = 0; lane < lanes; ++lane) {
      band.assign((std::size_t)size * stride, 0.0);
      double scale = 0;
      if (lane < group.count) {
        for (PetscInt a = 0; a < size; ++a)
          position[rows_[group.start + (std::size_t)a * lanes + lane]] = a;
        for (PetscInt a = 0; a < size; ++a) {
          const PetscInt row = rows_[group.start + (std::size_t)a * lanes + lane];
          for (PetscInt entry = row_start[row]; entry < row_start[row + 1]; ++entry) {
            const PetscInt b = position[columns[entry]];
            if (b < 0 || b > a || a - b > width) continue;
            band[(std::size_t)(a * stride + (a - b))] = values[entry];
            if (a == b) scale = std::max(scale, std::abs(values[entry]));
          }
        }
        for (PetscInt a = 0; a < size; ++a)
          position[rows_[group.start + (std::size_t)a * lanes + lane]] = -1;
      } else { // padding: the identity
        for (PetscInt a = 0; a < size; ++a)
          band[(std::size_t)(a * stride)] = 1.0;
        scale = 1.0;
      }
      // LDL^T in place: band(i, 0) <- D_i, band(i, k) <- L(i, i - k)
      for (PetscInt i = 0; i < size; ++i) {
        double *row = band.data() + i * stride;
        for (PetscInt j = std::max<PetscInt>(0, i - width); j < i; ++j) {
          const double *other = band.data() + j * stride;
          double sum = row[i - j];
          for (PetscInt k = std::max<PetscInt>(0, i - width); k < j; ++k)
            sum -= row[i - k] * band[(std::size_t)(k * stride)] * other[j - k];
          row[i - j] = sum / other[0];
        }
        double pivot = row[0];
        for (PetscInt k = std::max<PetscInt>(0, i - width); k < i; ++k)
          pivot -= row[i - k] * row[i - k] * band[(std::size_t)(k * stride)];
        if (!(std::abs(pivot) > 1e-13 * scale)) {
          const PetscInt line = line_of_[(std::size_t)(group.first_line + lane)];
          if (singular < 0 || line < singular) singular = line;
          pivot = 1.0; // finish the factor; the caller reports the singular line
        }
        row[0] = pivot;
      }
      for (PetscInt i = 0; i < size; ++i)
        for (int k = 0; k < stride; ++k)
          factors_[(group.start + (std::size_t)i * lanes) * stride + (std::size_t)k * lanes + lane] =
              band[(std::size_t)(i * stride + k)];
    }
  }
  return singular;
}

void LinePatchSmoother::Apply(const PetscScalar *residual, PetscScalar *result) const {
  std::vector<double> local;
  for (const Group &group : groups_) {
    const PetscInt size = group.size;
    const PetscInt *rows = rows_.data() + group.start;
    const double *band = factors_.data() + group.start * stride;
    local.assign((std::size_t)size * lanes, 0.0);
    double *x = local.data();
    for (PetscInt i = 0; i < size; ++i)
      for (int lane = 0; lane < lanes; ++lane) {
        const PetscInt row = rows[i * lanes + lane];
        x[i * lanes + lane] = row >= 0 ? residual[row] : 0.0;
      }
    for (PetscInt i = 0; i < size; ++i) { // L y = r
      const double *factor = band + i * lanes * stride;
      for (PetscInt k = 1; k <= std::min<PetscInt>(i, width); ++k)
        for (int lane = 0; lane < lanes; ++lane)
          x[i * lanes + lane] -= factor[k * lanes + lane] * x[(i - k) * lanes + lane];
    }
    for (PetscInt i = 0; i < size; ++i) // D z = y
      for (int lane = 0; lane < lanes; ++lane)
        x[i * lanes + lane] /= band[i * lanes * stride + lane];
    for (PetscInt i = size - 1; i >= 0; --i) // L^T x = z
      for (PetscInt k = 1; k <= std::min<PetscInt>(size - 1 - i, width); ++k) {
        const double *factor = band + (i + k) * lanes * stride;
        for (int lane = 0; lane < lanes; ++lane)
          x[i * lanes + lane] -= factor[k * lanes + lane] * x[(i + k) * lanes + lane];
      }
    for (PetscInt i = 0; i < size; ++i)
      for (int lane = 0; lane < lanes; ++lane) {
        const PetscInt row = rows[i * lanes + lane];
        if (row >= 0) result[row] += x[i * lanes + lane];
      }
  }
}

} // namespace mss
