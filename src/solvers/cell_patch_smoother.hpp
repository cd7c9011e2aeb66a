// Additive Schwarz over cell patches, the smoother of the cell multigrid (cell_multigrid.hpp):
//   z = sum_i R_i^T A_i^-1 R_i r,
// where patch i holds the free coordinates of one cell's 8 corners and A_i is the dense block of the
// matrix on them. The kernels of the volume constraint restricted to these patches span the whole
// kernel (runs/benchmarks/volume_constraint_kernel.py), the condition for a smoother of
// A + k B^T B that stays effective as k (nu -> 1/2) grows. Pure: no MPI, no PETSc objects.
#pragma once

#include <petscsys.h>

#include <vector>

namespace mss {

class CellPatchSmoother {
public:
  /// Patch p holds the local rows indices[offsets[p]] .. indices[offsets[p + 1] - 1].
  void SetPatches(std::vector<PetscInt> offsets, std::vector<PetscInt> indices);
  PetscInt PatchCount() const { return (PetscInt)offsets_.size() - 1; }

  /// Inverts the block of every patch of the square CSR matrix (rows, row_start, columns, values).
  /// Returns the first patch whose block is singular, or -1.
  PetscInt Factor(PetscInt rows, const PetscInt *row_start, const PetscInt *columns,
                  const PetscScalar *values);

  /// result += sum over patches of R^T A_p^-1 R residual (arrays of the local rows).
  void Apply(const PetscScalar *residual, PetscScalar *result) const;

  /// Patch p's rows and its inverse block (column-major, size x size).
  PetscInt PatchSize(PetscInt p) const { return offsets_[p + 1] - offsets_[p]; }
  const PetscInt *PatchRows(PetscInt p) const { return indices_.data() + offsets_[p]; }
  const float *PatchInverse(PetscInt p) const { return inverses_.data() + inverse_offsets_[p]; }

  /// Bytes held by the patch inverses.
  std::size_t InverseBytes() const { return inverses_.size() * sizeof(float); }

private:
  std::vector<PetscInt> offsets_{0}, indices_;
  std::vector<std::size_t> inverse_offsets_;
  /// Dense inverse of each patch block, symmetrized, column-major, in single precision: applying
  /// them streams these arrays and is bound by memory bandwidth (half the time of doubles); the
  /// rounding (1e-7 relative) is far below what a smoother needs.
  std::vector<float> inverses_;
};

} // namespace mss
