// Additive Schwarz over lattice lines, the second half of the cell multigrid's smoother
// (cell_multigrid.hpp):
//   z = sum_l R_l^T A_l^-1 R_l r,
// where line l holds the free coordinates of a run of consecutive particles along one lattice
// axis, in their order along it, and A_l is the block of the matrix on them. The volume constraint
// has kernel modes that live on whole lines, u_d = (-1)^i g(j, k) for a component d other than the
// line's axis i (each cell face sees two opposite corner displacements): every restriction of
// them to a cell patch violates a neighbouring cell's volume, so cell patches alone leave them to
// converge at the rate of the penalty (docs/performance.md). A line couples only consecutive
// particles, so its block is banded (half bandwidth 5 with 3 free coordinates per particle) and
// factored as banded LDL^T in O(length). The substitutions are sequential along a line, so lines of
// equal length are processed in groups of `lanes`, interleaved, one line per SIMD lane. Pure: no
// MPI, no PETSc objects.
#pragma once

#include <petscsys.h>

#include <vector>

namespace mss {

class LinePatchSmoother {
public:
  static constexpr int half_bandwidth = 5;
  static constexpr int lanes = 8;

  /// Line l holds the local rows indices[offsets[l]] .. indices[offsets[l + 1] - 1], in order.
  void SetLines(const std::vector<PetscInt> &offsets, const std::vector<PetscInt> &indices);
  PetscInt LineCount() const { return line_count_; }

  /// Factors the block of every line of the square CSR matrix (rows, row_start, columns, values).
  /// Entries further apart on a line than the half bandwidth are ignored (none exist for lattice
  /// lines). Returns the first line (in the order given to SetLines) whose block is singular, or -1.
  PetscInt Factor(PetscInt rows, const PetscInt *row_start, const PetscInt *columns,
                  const PetscScalar *values);

  /// result += sum over lines of R^T A_l^-1 R residual (arrays of the local rows).
  void Apply(const PetscScalar *residual, PetscScalar *result) const;

  /// Bytes held by the factors.
  std::size_t FactorBytes() const { return factors_.size() * sizeof(double); }

private:
  struct Group {
    PetscInt size;       ///< rows per line
    std::size_t start;   ///< first entry in rows_ (size * lanes of them, row-major by position)
    PetscInt first_line; ///< index of its lane-0 line in the order given to SetLines
    int count;           ///< lines in it (the other lanes are padding: identity, no rows)
  };
  PetscInt line_count_ = 0;
  std::vector<Group> groups_;
  std::vector<PetscInt> rows_;    ///< rows_[start + i * lanes + lane], -1 for padding
  std::vector<PetscInt> line_of_; ///< line (SetLines order) of each group's lane
  /// Per group row and lane, D and the band of L to its left: factors_[(start + i * lanes) *
  /// (half_bandwidth + 1) + k * lanes + lane] = D_i (k = 0) or L(i, i - k).
  std::vector<double> factors_;
};

} // namespace mss
