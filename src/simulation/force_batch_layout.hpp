// The layout of the explicit hot loop's batches (force_batches.hpp) from the classification of
// the local cells (ForceModel::ClassifyCells): row batches over the runs of cells along i, gathered
// batches for the other cells, the spring data in the kernel's spring-major order, and the schedule
// by which the loop sets the forces to zero. Serial, per rank.
#pragma once

#include "model/batched_forces.hpp"
#include "simulation/force_batches.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace mss {

/// The springs a non-interior cell owns: multiplicity (boundary) or summed stiffness (interface).
struct OwnedSprings {
  std::array<unsigned char, element_spring_count> multiplicity{};
  std::array<double, element_spring_count> stiffness{};
};

/// One cell of a class list: its local index, its sort key (material << 32 | owned springs) and
/// the index of its spring data.
struct ClassEntry {
  PetscInt cell;
  std::uint64_t key;
  size_t data;
};

/// The low faces (as LowAxes) of a cell owning the springs of bit pattern `pattern`.
unsigned PatternLowFaces(std::uint32_t pattern);

/// Splits a class list (in order) into row batches (8 consecutive entries with consecutive cells,
/// one key, contiguous corners; only when with_rows) and gathered batches of one material for the
/// rest.
void BuildBatches(const std::vector<ClassEntry> &entries, const std::vector<OwnedSprings> &springs,
                  const PetscInt *corners, CellClass cell_class, bool with_rows, CellBatches &batches);

/// The row batches of the interior and boundary cells (RowBatches): runs of cells consecutive
/// along i with contiguous corners (ContinuesRow), in local order; in_row[c] tells which cells
/// they hold. Interface cells stay out, and so do the cells without a neighbour at lower i (the
/// first of a row): the springs they own on their low face would be evaluated in all 8 lanes of a
/// batch for one of them. cell_class, keys and entries: per local cell, as the classification.
void BuildRowBatches(const std::vector<CellClass> &cell_class, const std::vector<std::uint64_t> &keys,
                     const std::vector<std::int32_t> &entries, const std::vector<OwnedSprings> &springs,
                     const std::vector<std::uint16_t> &materials, const PetscInt *corners, RowBatches &rows,
                     std::vector<bool> &in_row);

/// Fills the zeroing schedule of `rows` (its batches set) for local_count local particles.
void ScheduleForceZeroing(const PetscInt *corners, PetscInt local_count, RowBatches &rows);

} // namespace mss
