// The hot loop over all batches, included by each force_batches_<path>.cpp with the function
// name MSS_BATCH_FUNCTION and compiled with that path's instruction set.
#include "model/batched_forces.hpp"
#include "simulation/force_batches.hpp"

#include <algorithm>
#include <type_traits>

namespace mss {

namespace {

// The batches of one cell class: rows, then gathered batches.
template <CellClass cell_class, bool with_energy>
void ClassBatches(const BatchForceArguments &a, const CellBatches &batches, double *energies) {
  constexpr BatchLayout row = BatchLayout::contiguous;
  constexpr int springs = element_spring_count;
  for (size_t r = 0; r < batches.rows.size(); ++r) {
    const size_t offset = (size_t)springs * cell_batch * r;
    AddBatchForces<cell_class, with_energy, PetscInt, row>(
        a.constants[batches.row_materials[r]], a.positions, a.corners, &batches.rows[r], cell_batch,
        cell_class == CellClass::boundary ? batches.row_multiplicity.data() + offset : nullptr, a.forces, energies,
        a.pressure, cell_class == CellClass::interface ? batches.row_stiffness.data() + offset : nullptr);
  }
  for (size_t b = 0; b < batches.batch_starts.size(); ++b) {
    const size_t start = batches.batch_starts[b], offset = (size_t)springs * cell_batch * b;
    AddBatchForces<cell_class, with_energy>(
        a.constants[batches.batch_materials[b]], a.positions, a.corners, batches.cells.data() + start,
        (int)batches.BatchSize(b), cell_class == CellClass::boundary ? batches.multiplicity.data() + offset : nullptr,
        a.forces, energies, a.pressure,
        cell_class == CellClass::interface ? batches.stiffness.data() + offset : nullptr);
  }
}

template <bool with_energy> void AllBatches(const BatchForceArguments &a) {
  double local[2] = {0, 0};
  double *energies = with_energy ? a.energies : local;
  ClassBatches<CellClass::interior, with_energy>(a, *a.interior, energies);
  ClassBatches<CellClass::boundary, with_energy>(a, *a.boundary, energies);
  ClassBatches<CellClass::interface, with_energy>(a, *a.interface, energies);
}

} // namespace

void MSS_BATCH_FUNCTION(const BatchForceArguments &arguments) {
  if (arguments.energies)
    AllBatches<true>(arguments);
  else
    AllBatches<false>(arguments);
}

} // namespace mss
