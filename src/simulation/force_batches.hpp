// The explicit hot loop, the batched spring and volume forces of every local cell
// (model/batched_forces.hpp), compiled once per instruction set of x86-64 (baseline SSE2,
// AVX2 + FMA, AVX-512) and chosen at run time for the processor it runs on, so that one binary
// (the README's build) runs everywhere at the speed of its machine. Elsewhere: baseline only.
// -simd baseline|avx2|avx512 forces a path (for tests and benchmarks); the default, auto, takes the
// best one the processor has.
#pragma once

#include "model/material.hpp"

#include <petscsys.h>

#include <vector>

namespace mss {

/// Spring ownership for the explicit hot loop: local cells with all 26 neighbours (interior) and
/// the others (boundary, with the multiplicity of their 28 springs).
struct CellBatches {
  std::vector<PetscInt> rows;                  ///< first cell of each contiguous row of 8 cells
  std::vector<PetscInt> cells;                 ///< the other cells, batched by 8 in this order
  std::vector<unsigned char> row_multiplicity; ///< boundary: 28 per cell of rows (8 per row)
  std::vector<unsigned char> multiplicity;     ///< boundary: 28 per entry of cells
};

/// What one evaluation of the hot loop reads and writes (local arrays, ghosts included).
struct BatchForceArguments {
  const ElementConstants *constants = nullptr;
  const double *positions = nullptr;
  const PetscInt *corners = nullptr;
  const CellBatches *interior = nullptr, *boundary = nullptr;
  const double *pressure = nullptr; ///< per local cell, or null (see AddBatchForces)
  double *forces = nullptr;
  double *energies = nullptr; ///< spring, volume; null: forces only
};

enum class SimdPath { baseline, avx2, avx512 };
const char *SimdPathName(SimdPath path);

/// Adds the forces of all batches with the given instruction set (which the processor must have).
void AddAllBatchForces(SimdPath path, const BatchForceArguments &arguments);

/// The best path this processor and build support.
SimdPath BestSimdPath();
/// The path in use: -simd (read once, by ReadSimdOption) or the best one.
SimdPath ActiveSimdPath();
/// Reads -simd auto|baseline|avx2|avx512; a path the processor lacks is an input error.
PetscErrorCode ReadSimdOption(MPI_Comm comm);

// One per compiled path (force_batches_<path>.cpp).
void AddAllBatchForcesBaseline(const BatchForceArguments &arguments);
void AddAllBatchForcesAvx2(const BatchForceArguments &arguments);
void AddAllBatchForcesAvx512(const BatchForceArguments &arguments);

} // namespace mss
