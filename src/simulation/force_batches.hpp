// The explicit hot loop, the batched spring and volume forces of every local cell
// (model/batched_forces.hpp), compiled once per instruction set of x86-64 (baseline SSE2,
// AVX2 + FMA, AVX-512) and chosen at run time for the processor it runs on, so that one binary
// (the README's build) runs everywhere at the speed of its machine. Elsewhere: baseline only.
// -simd baseline|avx2|avx512 forces a path (for tests and benchmarks); the default, auto, takes the
// best one the processor has.
#pragma once

#include "model/material.hpp"

#include <petscsys.h>

#include <array>
#include <cstdint>
#include <vector>

namespace mss {

/// Spring ownership for the explicit hot loop, one list per cell class: interior cells (all 26
/// neighbours exist and share the cell's material), boundary cells (the others whose springs
/// each join cells of one material: the multiplicity of their 28 springs) and interface cells (a
/// spring they own joins cells of different materials: its summed stiffness). Every batch holds
/// cells of one material, whose constants it uses.
struct CellBatches {
  std::vector<PetscInt> rows;                 ///< first cell of each contiguous row of 8 cells
  std::vector<PetscInt> row_corners;          ///< the 8 corners of each row's first cell
  std::vector<std::uint16_t> row_materials;   ///< material of each row
  std::vector<PetscInt> cells;                ///< the other cells, in batches of up to 8
  std::vector<size_t> batch_starts;           ///< first entry of cells of each batch
  std::vector<std::uint16_t> batch_materials; ///< material of each batch
  std::vector<std::uint8_t> low_faces;        ///< boundary: the low faces of each batch's cells
  std::vector<std::uint8_t> row_low_faces;    ///< boundary: the low faces of each row's cells
  // Spring data per batch: 28 springs x 8 lanes (a lane per cell of the batch, zero past its cells).
  std::vector<unsigned char> row_multiplicity; ///< boundary: per row
  std::vector<unsigned char> multiplicity;     ///< boundary: per gathered batch
  std::vector<double> row_stiffness;           ///< interface: per row
  std::vector<double> stiffness;               ///< interface: per gathered batch
  // Batches taken out of the loop by separations (their cells moved elsewhere): empty, or one
  // flag per row and per gathered batch.
  std::vector<std::uint8_t> row_skipped, batch_skipped;

  size_t BatchCount() const { return rows.size() + batch_starts.size(); }
  size_t BatchSize(size_t batch) const {
    return (batch + 1 < batch_starts.size() ? batch_starts[batch + 1] : cells.size()) - batch_starts[batch];
  }
};

/// The row batches of the interior and boundary cells, in lattice order: runs of cells consecutive
/// along i with contiguous corners, each split into batches of 8 (model/batched_forces.hpp,
/// contiguous layout), the last one ending at the run's end and sharing lanes with the one before.
/// A batch of 8 interior cells of its own is an interior batch; any other a boundary batch of the
/// low faces of its cells, with 28 springs x 8 lanes of multiplicities (the bulk's for interior
/// cells, 0 in the lanes of the batch before).
struct RowBatches {
  static constexpr std::uint8_t interior = 8; ///< kind of an interior batch; 0 .. 7: boundary, low faces
  static constexpr std::uint8_t skipped = 9;  ///< a batch taken out by a separation (its zeroing stays)
  std::vector<PetscInt> first;                ///< local cell of lane 0
  std::vector<PetscInt> corners;              ///< the 8 corners of each batch's lane 0
  std::vector<std::uint8_t> count;            ///< the batch's own cells: its last `count` lanes
  std::vector<std::uint8_t> kind;             ///< interior, or a boundary batch's low faces
  std::vector<std::uint16_t> material;
  std::vector<std::uint32_t> data;         ///< boundary batches: their block of multiplicity
  std::vector<unsigned char> multiplicity; ///< 28 springs x 8 lanes per boundary batch
  // The forces are set to zero inside the loop: each local particle's just before the first row
  // batch that adds to it (its cache lines are coming in then anyway), those of the particles no
  // row batch touches before the loop. Ranges of particles (first, count).
  std::vector<std::uint32_t> zero_begin;            ///< per batch and one past: its zero_ranges
  std::vector<std::array<PetscInt, 2>> zero_ranges; ///< zeroed before a batch
  std::vector<std::array<PetscInt, 2>> zero_first;  ///< zeroed before the loop

  size_t Count(bool interior_kind) const {
    size_t n = 0;
    for (std::uint8_t k : kind)
      n += k != skipped && (k == interior) == interior_kind;
    return n;
  }
};

/// What one evaluation of the hot loop sets (local arrays, ghosts included).
struct BatchForceArguments {
  const ElementConstants *constants = nullptr; ///< per material
  const double *positions = nullptr;
  const PetscInt *corners = nullptr;
  const RowBatches *rows = nullptr; ///< interior and boundary rows
  const CellBatches *interior = nullptr, *boundary = nullptr, *interface = nullptr;
  /// cells taken out of the batches above by separations: interior, boundary, interface
  const CellBatches *reached[3] = {nullptr, nullptr, nullptr};
  const double *pressure = nullptr; ///< per local cell, or null (see AddBatchForces)
  double *forces = nullptr;
  double *energies = nullptr; ///< spring, volume; null: forces only
};

enum class SimdPath { baseline, avx2, avx512 };
const char *SimdPathName(SimdPath path);

/// forces = the sum of the forces of all batches (every local particle, ghosts included; zeroed by
/// the loop itself, RowBatches), with the given instruction set (which the processor must have).
void AllBatchForces(SimdPath path, const BatchForceArguments &arguments);

/// The best path this processor and build support.
SimdPath BestSimdPath();
/// The path in use: -simd (read once, by ReadSimdOption) or the best one.
SimdPath ActiveSimdPath();
/// Reads -simd auto|baseline|avx2|avx512; a path the processor lacks is an input error.
PetscErrorCode ReadSimdOption(MPI_Comm comm);

// One per compiled path (force_batches_<path>.cpp).
void AllBatchForcesBaseline(const BatchForceArguments &arguments);
void AllBatchForcesAvx2(const BatchForceArguments &arguments);
void AllBatchForcesAvx512(const BatchForceArguments &arguments);
void AllBatchForcesAvx512Zen(const BatchForceArguments &arguments);

} // namespace mss
