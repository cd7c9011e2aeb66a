// The hot loop over all batches, included by each force_batches_<path>.cpp with the function
// name MSS_BATCH_FUNCTION and compiled with that path's instruction set.
#include "model/batched_forces.hpp"
#include "simulation/force_batches.hpp"

#include <algorithm>
#include <type_traits>

namespace mss {

namespace {

template <bool with_energy> void AllBatches(const BatchForceArguments &a) {
  constexpr CellClass interior = CellClass::interior, boundary = CellClass::boundary;
  constexpr BatchLayout row = BatchLayout::contiguous;
  const ElementConstants &k = *a.constants;
  const CellBatches &in = *a.interior, &out = *a.boundary;
  double local[2] = {0, 0};
  double *energies = with_energy ? a.energies : local;
  for (const PetscInt first : in.rows)
    AddBatchForces<interior, with_energy, PetscInt, row>(k, a.positions, a.corners, &first, cell_batch,
                                                         nullptr, a.forces, energies, a.pressure);
  for (size_t r = 0; r < out.rows.size(); ++r)
    AddBatchForces<boundary, with_energy, PetscInt, row>(
        k, a.positions, a.corners, &out.rows[r], cell_batch,
        out.row_multiplicity.data() + element_spring_count * cell_batch * r, a.forces, energies, a.pressure);
  const size_t interior_count = in.cells.size(), boundary_count = out.cells.size();
  for (size_t c = 0; c < interior_count; c += cell_batch)
    AddBatchForces<interior, with_energy>(k, a.positions, a.corners, in.cells.data() + c,
                                          (int)std::min<size_t>(cell_batch, interior_count - c), nullptr,
                                          a.forces, energies, a.pressure);
  for (size_t c = 0; c < boundary_count; c += cell_batch)
    AddBatchForces<boundary, with_energy>(k, a.positions, a.corners, out.cells.data() + c,
                                          (int)std::min<size_t>(cell_batch, boundary_count - c),
                                          out.multiplicity.data() + element_spring_count * c, a.forces,
                                          energies, a.pressure);
}

} // namespace

void MSS_BATCH_FUNCTION(const BatchForceArguments &arguments) {
  if (arguments.energies)
    AllBatches<true>(arguments);
  else
    AllBatches<false>(arguments);
}

} // namespace mss
