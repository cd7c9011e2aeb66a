// The hot loop over all batches, included by each force_batches_<path>.cpp with the function
// name MSS_BATCH_FUNCTION and compiled with that path's instruction set.
#include "model/batched_forces.hpp"
#include "simulation/force_batches.hpp"

#include <algorithm>
#include <type_traits>

namespace mss {

namespace {

constexpr int springs = element_spring_count;

/// values[0 .. count - 1] = 0 by vector stores, the last one masked (GCC turns a loop of scalar
/// stores into a call of memset, which costs more than the stores of a batch).
MSS_KERNEL_INLINE void ZeroForces(double *values, PetscInt count) {
  PetscInt n = 0;
  for (; n + lane_width <= count; n += lane_width)
    StoreLanes(values + n, Broadcast(0.0));
#if defined(__AVX512F__)
  if (n < count) _mm512_mask_storeu_pd(values + n, (__mmask8)((1u << (count - n)) - 1), _mm512_setzero_pd());
#else
  std::fill(values + n, values + count, 0.0);
#endif
}

/// A boundary batch with its low faces known at compile time: arguments as AddBatchForces's.
template <bool with_energy, BatchLayout layout, typename... Arguments>
void BoundaryBatch(unsigned low_faces, const Arguments &...arguments) {
  Unrolled(std::make_integer_sequence<int, 8>{}, [&](auto faces) {
    if (low_faces == (unsigned)faces)
      AddBatchForces<CellClass::boundary, with_energy, PetscInt, layout, (unsigned)faces>(arguments...);
  });
}

// The row batches of interior and boundary cells, in lattice order (a skipped batch matches no
// kind: only its zeroing is done).
template <bool with_energy> void Rows(const BatchForceArguments &a, double *energies) {
  constexpr BatchLayout row = BatchLayout::contiguous;
  const RowBatches &rows = *a.rows;
  for (size_t r = 0; r < rows.first.size(); ++r) {
    for (std::uint32_t z = rows.zero_begin[r]; z < rows.zero_begin[r + 1]; ++z)
      ZeroForces(a.forces + 3 * rows.zero_ranges[z][0], 3 * rows.zero_ranges[z][1]);
    const ElementConstants &constants = a.constants[rows.material[r]];
    if (rows.kind[r] == RowBatches::interior)
      AddBatchForces<CellClass::interior, with_energy, PetscInt, row>(
          constants, a.positions, &rows.corners[8 * r], &rows.first[r], cell_batch, nullptr, a.forces,
          energies, a.pressure);
    else
      BoundaryBatch<with_energy, row>(rows.kind[r], constants, a.positions, &rows.corners[8 * r],
                                      &rows.first[r], (int)rows.count[r],
                                      rows.multiplicity.data() + (size_t)springs * cell_batch * rows.data[r],
                                      a.forces, energies, a.pressure, (const double *)nullptr);
  }
}

// The batches of one cell class: rows (interface cells), then gathered batches.
template <CellClass cell_class, bool with_energy>
void ClassBatches(const BatchForceArguments &a, const CellBatches &batches, double *energies) {
  constexpr BatchLayout row = BatchLayout::contiguous;
  for (size_t r = 0; r < batches.rows.size(); ++r) {
    if (!batches.row_skipped.empty() && batches.row_skipped[r]) continue;
    const size_t offset = (size_t)springs * cell_batch * r;
    const ElementConstants &constants = a.constants[batches.row_materials[r]];
    if constexpr (cell_class == CellClass::boundary)
      BoundaryBatch<with_energy, row>(batches.row_low_faces[r], constants, a.positions,
                                      &batches.row_corners[8 * r], &batches.rows[r], cell_batch,
                                      batches.row_multiplicity.data() + offset, a.forces, energies,
                                      a.pressure, (const double *)nullptr);
    else
      AddBatchForces<cell_class, with_energy, PetscInt, row>(
          constants, a.positions, &batches.row_corners[8 * r], &batches.rows[r], cell_batch, nullptr,
          a.forces, energies, a.pressure,
          cell_class == CellClass::interface ? batches.row_stiffness.data() + offset : nullptr);
  }
  for (size_t b = 0; b < batches.batch_starts.size(); ++b) {
    if (!batches.batch_skipped.empty() && batches.batch_skipped[b]) continue;
    const size_t start = batches.batch_starts[b], offset = (size_t)springs * cell_batch * b;
    const ElementConstants &constants = a.constants[batches.batch_materials[b]];
    const PetscInt *cells = batches.cells.data() + start;
    const int count = (int)batches.BatchSize(b);
    if constexpr (cell_class == CellClass::boundary)
      BoundaryBatch<with_energy, BatchLayout::gathered>(
          batches.low_faces[b], constants, a.positions, a.corners, cells, count,
          batches.multiplicity.data() + offset, a.forces, energies, a.pressure, (const double *)nullptr);
    else
      AddBatchForces<cell_class, with_energy>(
          constants, a.positions, a.corners, cells, count, nullptr, a.forces, energies, a.pressure,
          cell_class == CellClass::interface ? batches.stiffness.data() + offset : nullptr);
  }
}

template <bool with_energy> void AllBatches(const BatchForceArguments &a) {
  double local[2] = {0, 0};
  double *energies = with_energy ? a.energies : local;
  for (const std::array<PetscInt, 2> &range : a.rows->zero_first)
    std::fill_n(a.forces + 3 * range[0], 3 * range[1], 0.0);
  Rows<with_energy>(a, energies);
  ClassBatches<CellClass::interior, with_energy>(a, *a.interior, energies);
  ClassBatches<CellClass::boundary, with_energy>(a, *a.boundary, energies);
  ClassBatches<CellClass::interface, with_energy>(a, *a.interface, energies);
  if (a.reached[0]) { // the cells separations took out of the batches above
    ClassBatches<CellClass::interior, with_energy>(a, *a.reached[0], energies);
    ClassBatches<CellClass::boundary, with_energy>(a, *a.reached[1], energies);
    ClassBatches<CellClass::interface, with_energy>(a, *a.reached[2], energies);
  }
}

} // namespace

void MSS_BATCH_FUNCTION(const BatchForceArguments &arguments) {
  if (arguments.energies)
    AllBatches<true>(arguments);
  else
    AllBatches<false>(arguments);
}

} // namespace mss
