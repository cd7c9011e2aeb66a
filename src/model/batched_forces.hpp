// The spring and volume-correction forces of a batch of cells at once, in structure-of-arrays
// form (component, corner, lane): every operation acts on a register of lanes, a cell each
// (model/kernel_lanes.hpp), and a batch's corner positions and forces are arrays of registers
// with indices known at compile time, so that they stay in registers from load to store (the
// kernel does arithmetic, not loads and stores of partial sums). The explicit time step's hot
// loop. Same physics as spring_element.hpp and volume_element.hpp (tested against them); no MPI,
// no PETSc.
#pragma once

#include "model/element_topology.hpp"
#include "model/kernel_lanes.hpp"
#include "model/material.hpp"

#include <array>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi" // Lanes by value: see kernel_lanes.hpp

namespace mss {
inline namespace MSS_SIMD_NAMESPACE {

/// Each spring of the lattice is evaluated once per force evaluation, by the cell that owns it:
/// the existing cell of lowest id among the up to 4 cells sharing it, with the stiffness summed
/// over all of them. An interior cell (all 26 neighbours exist) owns the 13 springs of
/// interior_springs with bulk stiffness (ke, kf, kc); any other cell carries a multiplicity per
/// spring: the number of existing cells sharing it, 0 when another cell owns it. The volume term
/// is per cell as before. This halves the spring work of the hot loop (13 instead of 28 springs
/// per cell) without changing the sum (spring_element.hpp stays the per-cell reference).
/// Interface cells own a spring that joins cells of different materials: they carry each owned
/// spring's summed stiffness instead of a multiplicity.
enum class CellClass { interior, boundary, interface };

/// Where the corners of a batch lie. gathered: cell c of the batch is local cell cells[c], its
/// corners anywhere. contiguous: the batch is cells[0] .. cells[0] + 7, 8 neighbours in a
/// row along i whose corner a is local particle first_corners[a] + c for cell c (runs of owned
/// particles in lattice order; first_corners: the 8 corners of cells[0]): corners 2r and 2r + 1
/// then form a row of 9 consecutive particles, loaded and stored with vector instructions instead
/// of 24 scalar moves per cell.
enum class BatchLayout { gathered, contiguous };

/// Stiffness share of one cell for each spring kind (ke/4, kf/2, kc), indexed by SpringKind.
inline std::array<double, 3> SpringShares(const ElementConstants &constants) {
  return {constants.edge_stiffness, constants.face_stiffness, constants.inner_stiffness};
}
inline std::array<double, 3> RestLengths(const ElementConstants &constants) {
  return {constants.edge_length, constants.face_length, constants.inner_length};
}

/// Corner positions and forces of a batch, x[component][corner] with a lane per cell.
using BatchCorners = Lanes[3][corner_count];

/// What a batch's forces are made of, computed from all three components of its corners first:
/// each spring's scale k (L - L0) / L, and the volume term's -pressure/4 times the cross products
/// yz, zx, xy of its averaged edge vectors (per component). The forces are then summed one
/// component at a time (ComponentForces), so that a component's 8 corner positions and forces and
/// these scales fit the registers.
struct BatchScales {
  Lanes spring[element_spring_count]; ///< interior batches: by owned spring (interior_springs order)
  Lanes volume[3][3];                 ///< [component][yz, zx, xy]
};

/// One spring's scale k (L - L0) / L (and its energy).
template <bool with_energy>
MSS_KERNEL_INLINE Lanes SpringScale(const BatchCorners &x, int i, int j, double rest, Lanes stiffness,
                                    Lanes &energy) {
  const Lanes dx = x[0][j] - x[0][i], dy = x[1][j] - x[1][i], dz = x[2][j] - x[2][i];
  const Lanes squared = dx * dx + dy * dy + dz * dz;
  if constexpr (with_energy) {
    const Lanes stretch = squared * InverseSquareRoots(squared) - rest;
    energy += 0.5 * stiffness * stretch * stretch;
  }
  return SpringScaleOfSquared(squared, stiffness, rest); // the same with or without energy
}

/// The volume term's scales with the cells' own pressure s (V - V0), or the given one. The edge
/// vectors e[axis][component] by a butterfly over the corners (a = i + 2 j + 4 k): sums and
/// differences along i, then along j and k.
template <bool with_energy, bool from_given>
MSS_KERNEL_INLINE void VolumeScales(const ElementConstants &constants, const BatchCorners &x, Lanes given,
                                    const Lanes *weight, Lanes (&volume)[3][3], Lanes &energy) {
  // e: 4 times the averaged edge vectors (their sums); the powers of 2 left out (4 in e, 16 in the
  // cross products, 64 in the volume) go into the constants: the same bits (scaling by a power of 2
  // is exact), two dependent multiplications fewer on the volume term's chain
  Lanes e[3][3];
  for (int d = 0; d < 3; ++d) {
    const Lanes *v = x[d];
    const Lanes p0 = v[1] + v[0], p1 = v[3] + v[2], p2 = v[5] + v[4], p3 = v[7] + v[6];
    const Lanes m0 = v[1] - v[0], m1 = v[3] - v[2], m2 = v[5] - v[4], m3 = v[7] - v[6];
    e[0][d] = (m0 + m1) + (m2 + m3);
    e[1][d] = (p1 - p0) + (p3 - p2);
    e[2][d] = (p2 + p3) - (p0 + p1);
  }
  const Lanes yz[3] = {e[1][1] * e[2][2] - e[1][2] * e[2][1], e[1][2] * e[2][0] - e[1][0] * e[2][2],
                       e[1][0] * e[2][1] - e[1][1] * e[2][0]};
  const Lanes zx[3] = {e[2][1] * e[0][2] - e[2][2] * e[0][1], e[2][2] * e[0][0] - e[2][0] * e[0][2],
                       e[2][0] * e[0][1] - e[2][1] * e[0][0]};
  const Lanes xy[3] = {e[0][1] * e[1][2] - e[0][2] * e[1][1], e[0][2] * e[1][0] - e[0][0] * e[1][2],
                       e[0][0] * e[1][1] - e[0][1] * e[1][0]};
  const Lanes change =
      (e[0][0] * yz[0] + e[0][1] * yz[1] + e[0][2] * yz[2]) * (1.0 / 64) - constants.rest_volume;
  Lanes scale; // -1/4 of the pressure, over 16 (the cross products' factor)
  if constexpr (from_given)
    scale = (-1.0 / 64) * given;
  else
    scale = ((-1.0 / 64) * constants.volume_energy_scale) * change;
  if (weight) scale *= *weight; // lanes of weight 0: cells of another batch
  if constexpr (with_energy)
    energy += (weight ? *weight : Broadcast(1.0)) * (0.5 * constants.volume_energy_scale * change * change);
  for (int d = 0; d < 3; ++d)
    volume[d][0] = scale * yz[d], volume[d][1] = scale * zx[d], volume[d][2] = scale * xy[d];
}

/// Whether a non-interior batch evaluates spring s: boundary batches every spring their cells can
/// own with their low faces (known at compile time: a lane that does not own one has stiffness 0),
/// interface batches (low_faces 7) those whose stiffness is nonzero in some lane (evaluated[s]).
template <CellClass cell_class, unsigned low_faces, int s>
MSS_KERNEL_INLINE bool Evaluated(const bool *evaluated) {
  if constexpr (!OwnableWithLowFaces(element_springs[s], low_faces))
    return false;
  else if constexpr (cell_class == CellClass::boundary)
    return true;
  else
    return evaluated[s];
}

/// The scales of one batch. Interior batches evaluate the 13 springs they own with bulk
/// stiffness; the others the springs of Evaluated with their stiffness per lane (stiffness[s]),
/// and the volume term times volume_weight (null: 1).
template <CellClass cell_class, unsigned low_faces, bool with_energy, bool from_given>
MSS_KERNEL_INLINE void ComputeBatchScales(const ElementConstants &constants, const BatchCorners &x,
                                          const Lanes *stiffness, const bool *evaluated, Lanes given,
                                          const Lanes *volume_weight, BatchScales &scales,
                                          Lanes energies[2]) {
  const std::array<double, 3> shares = SpringShares(constants), rests = RestLengths(constants);
  if constexpr (cell_class == CellClass::interior) {
    constexpr double sharing[3] = {4, 2, 1}; // cells sharing an edge, a face diagonal, an inner diagonal
    Unrolled(std::make_integer_sequence<int, interior_spring_count>{}, [&](auto n) MSS_KERNEL_LAMBDA {
      constexpr ElementSpring spring = element_springs[interior_springs[n]];
      const int kind = (int)spring.kind;
      scales.spring[n] = SpringScale<with_energy>(x, spring.first, spring.second, rests[kind],
                                                  Broadcast(sharing[kind] * shares[kind]), energies[0]);
    });
  } else {
    Unrolled(std::make_integer_sequence<int, element_spring_count>{}, [&](auto s) MSS_KERNEL_LAMBDA {
      constexpr ElementSpring spring = element_springs[s];
      if constexpr (OwnableWithLowFaces(spring, low_faces)) {
        if (Evaluated<cell_class, low_faces, s>(evaluated))
          scales.spring[s] = SpringScale<with_energy>(x, spring.first, spring.second, rests[(int)spring.kind],
                                                      stiffness[s], energies[0]);
        else // interface batches only
          scales.spring[s] = Broadcast(0.0);
      }
    });
  }
  if (constants.has_volume_correction)
    VolumeScales<with_energy, from_given>(constants, x, given, volume_weight, scales.volume, energies[1]);
}

/// Component d of the forces on the 8 corners: each spring's scale times its difference along d
/// on both ends, then the volume term: scale (s_i yz + s_j zx + s_k xy) on corner a with the
/// corner's sides s = +-1, by the butterfly backwards.
template <CellClass cell_class, unsigned low_faces>
MSS_KERNEL_INLINE void ComponentForces(const BatchCorners &x, int d, const BatchScales &scales,
                                       const bool *evaluated, bool has_volume_correction,
                                       Lanes (&f)[corner_count]) {
  for (int a = 0; a < corner_count; ++a)
    f[a] = Broadcast(0.0);
  const Lanes *p = x[d];
  if constexpr (cell_class == CellClass::interior)
    Unrolled(std::make_integer_sequence<int, interior_spring_count>{}, [&](auto n) MSS_KERNEL_LAMBDA {
      constexpr ElementSpring spring = element_springs[interior_springs[n]];
      const Lanes delta = p[spring.second] - p[spring.first];
      f[spring.first] += scales.spring[n] * delta, f[spring.second] -= scales.spring[n] * delta;
    });
  else
    Unrolled(std::make_integer_sequence<int, element_spring_count>{}, [&](auto s) MSS_KERNEL_LAMBDA {
      constexpr ElementSpring spring = element_springs[s];
      if (Evaluated<cell_class, low_faces, s>(evaluated)) {
        const Lanes delta = p[spring.second] - p[spring.first];
        f[spring.first] += scales.spring[s] * delta, f[spring.second] -= scales.spring[s] * delta;
      }
    });
  if (!has_volume_correction) return;
  const Lanes u = scales.volume[d][0], v = scales.volume[d][1], w = scales.volume[d][2];
  const Lanes plus = u + v, minus = u - v; // s_i = s_j, s_i = -s_j
  const Lanes ppp = plus + w, ppm = plus - w, pmp = minus + w, pmm = minus - w;
  f[7] += ppp, f[3] += ppm, f[5] += pmp, f[1] += pmm; // s_i = +1
  f[0] -= ppp, f[4] -= ppm, f[2] -= pmp, f[6] -= pmm; // s_i = -1
}

/// Corner positions of a batch in memory, x[component][corner][cell].
using BatchMemory = double[3][corner_count][cell_batch];

/// Gathered batch: cell c's corners from anywhere (lanes past count copy the first cell; their
/// results are dropped).
template <typename Index>
inline void GatherCorners(const double *positions, const Index *corners, const Index *cells, int count,
                          BatchMemory &x) {
  for (int c = 0; c < cell_batch; ++c) {
    const Index cell = cells[c < count ? c : 0];
    for (int a = 0; a < corner_count; ++a) {
      const double *p = positions + 3 * corners[8 * cell + a];
      x[0][a][c] = p[0], x[1][a][c] = p[1], x[2][a][c] = p[2];
    }
  }
}
template <typename Index>
inline void ScatterForces(const BatchMemory &f, double *forces, const Index *corners, const Index *cells,
                          int count) {
  for (int c = 0; c < count; ++c)
    for (int a = 0; a < corner_count; ++a) {
      double *target = forces + 3 * corners[8 * cells[c] + a];
      target[0] += f[0][a][c], target[1] += f[1][a][c], target[2] += f[2][a][c];
    }
}

// A row batch: corners 2r and 2r + 1 (low and high i) are the cell_batch + 1 consecutive
// particles starting at corner 2r of the first cell (first_corners: its 8 particles), one
// row load each, shifted by a cell. The forces of the low and high corners of each row are
// summed first (the high corner of cell c is the low corner of cell c + 1), then one
// read-modify-write per particle: storing corner 2r and then loading the overlapping corner
// 2r + 1 would stall on store-to-load forwarding.
template <typename Index>
inline void LoadRowCorners(const double *positions, const Index *first_corners, BatchMemory &x) {
  constexpr int B = cell_batch;
  for (int r = 0; r < corner_count / 2; ++r) {
    const double *p = positions + 3 * first_corners[2 * r];
    alignas(64) double row[3][B + 1];
#pragma omp simd
    for (int n = 0; n <= B; ++n)
      row[0][n] = p[3 * n], row[1][n] = p[3 * n + 1], row[2][n] = p[3 * n + 2];
    for (int d = 0; d < 3; ++d)
#pragma omp simd
      for (int c = 0; c < B; ++c)
        x[d][2 * r][c] = row[d][c], x[d][2 * r + 1][c] = row[d][c + 1];
  }
}
template <typename Index>
inline void AddRowForces(const BatchMemory &f, double *forces, const Index *first_corners) {
  constexpr int B = cell_batch;
  for (int r = 0; r < corner_count / 2; ++r) {
    alignas(64) double row[3][B + 1];
    for (int d = 0; d < 3; ++d) {
      row[d][0] = f[d][2 * r][0];
#pragma omp simd
      for (int c = 1; c < B; ++c)
        row[d][c] = f[d][2 * r][c] + f[d][2 * r + 1][c - 1];
      row[d][B] = f[d][2 * r + 1][B - 1];
    }
    double *target = forces + 3 * first_corners[2 * r];
#pragma omp simd
    for (int n = 0; n <= B; ++n)
      target[3 * n] += row[0][n], target[3 * n + 1] += row[1][n], target[3 * n + 2] += row[2][n];
  }
}
#if defined(__AVX512F__)
// The same in registers (a batch is one register).
template <typename Index>
MSS_KERNEL_INLINE void LoadRowCornerLanes(const double *positions, const Index *first_corners,
                                          BatchCorners &x) {
  for (int r = 0; r < corner_count / 2; ++r) {
    const double *p = positions + 3 * first_corners[2 * r];
    Lanes row[3];
    LoadParticleRow(p, row);
    for (int d = 0; d < 3; ++d)
      x[d][2 * r] = row[d], x[d][2 * r + 1] = ShiftDown(row[d], p[3 * cell_batch + d]);
  }
}
/// Row sums of component d (corners 2r and 2r + 1 of row r: cell_batch + 1 particles) into sums.
MSS_KERNEL_INLINE void RowSumLanes(const Lanes (&f)[corner_count], int d,
                                   double (&sums)[corner_count / 2][3][cell_batch + 1]) {
  for (int r = 0; r < corner_count / 2; ++r) {
    StoreLanes(sums[r][d], f[2 * r] + ShiftUp(f[2 * r + 1]));
    sums[r][d][cell_batch] = f[2 * r + 1][cell_batch - 1];
  }
}
template <typename Index>
MSS_KERNEL_INLINE void AddRowSums(const double (&sums)[corner_count / 2][3][cell_batch + 1], double *forces,
                                  const Index *first_corners) {
  for (int r = 0; r < corner_count / 2; ++r) {
    double *target = forces + 3 * first_corners[2 * r];
    const Lanes row[3] = {LoadLanes(sums[r][0]), LoadLanes(sums[r][1]), LoadLanes(sums[r][2])};
    AddToParticleRow(target, row);
    for (int d = 0; d < 3; ++d)
      target[3 * cell_batch + d] += sums[r][d][cell_batch];
  }
}
#else
// Never instantiated without AVX-512 (a row batch is then more than one register).
template <typename Index> void LoadRowCornerLanes(const double *, const Index *, BatchCorners &) {}
inline void RowSumLanes(const Lanes (&)[corner_count], int, double (&)[corner_count / 2][3][cell_batch + 1]) {
}
template <typename Index>
void AddRowSums(const double (&)[corner_count / 2][3][cell_batch + 1], double *, const Index *) {}
#endif

/// Adds the forces of `count` (<= cell_batch) cells to `forces`, and, when with_energy, their
/// spring and volume energies to energies[0] and energies[1]. Cell c of the batch is local cell
/// cells[c], with corner a at local particle corners[8 cells[c] + a]; positions and forces hold 3
/// values per local particle. Boundary batches read the multiplicity of spring s of cell c at
/// multiplicity[cell_batch s + c] (0 for the lanes that are not the batch's cells), and evaluate
/// the springs their cells can own with the low faces `low_faces` (OwnableWithLowFaces).
/// A contiguous batch's lanes are cells[0] + c, and `corners` holds the 8 corners of cells[0]
/// only: its layout keeps that copy, because the lattice's corner array (32 bytes a cell) would
/// stream through the caches for 4 values every 8 cells, beside 72 bytes a particle of positions
/// and forces. Its cells are the last `count` lanes: the lanes before are cells of the previous
/// batch of the row (a row's last batch ends at the row's end), which must have multiplicity 0
/// (boundary) and whose volume term is masked.
/// pressure, when not null, holds a pressure per local cell that replaces the volume term's own
/// scale (V - V0): the force on corner a is then -pressure dV/dP_a (the implicit-volume
/// integrator's explicit part; energies stay those of the state). Interface batches read the
/// stiffness of spring s of cell c at spring_stiffness[cell_batch s + c] (0: not owned or c >= count).
template <CellClass cell_class, bool with_energy, typename Index, BatchLayout layout = BatchLayout::gathered,
          unsigned low_faces = 7>
inline void AddBatchForces(const ElementConstants &constants, const double *positions, const Index *corners,
                           const Index *cells, int count, const unsigned char *multiplicity, double *forces,
                           double energies[2], const double *pressure = nullptr,
                           const double *spring_stiffness = nullptr) {
  constexpr int B = cell_batch, W = lane_width;
  constexpr bool contiguous = layout == BatchLayout::contiguous;
  // With AVX-512 a row batch is one register per corner and component from load to store. Else
  // (and for gathered batches) the corners pass through memory, x[component][corner][cell], and
  // the batch through the registers in sub-batches of W cells.
  constexpr bool in_registers = contiguous && W == B;
  // the lanes of the batch's own cells: [first_lane, last_lane)
  const int first_lane = contiguous ? B - count : 0, last_lane = contiguous ? B : count;
  alignas(64) double x_memory[in_registers ? 1 : 3][corner_count][B],
      f_memory[in_registers ? 1 : 3][corner_count][B];
  if constexpr (!in_registers) {
    if constexpr (contiguous)
      LoadRowCorners(positions, corners, x_memory);
    else
      GatherCorners(positions, corners, cells, count, x_memory);
  }
  alignas(64) double given[B] = {};
  if (pressure)
    for (int c = 0; c < B; ++c)
      given[c] = pressure[contiguous ? cells[0] + c : cells[c < count ? c : 0]];
  alignas(64) double row_sums[in_registers ? corner_count / 2 : 1][3][B + 1];
  for (int h = 0; h < B / W; ++h) {
    BatchCorners x;
    if constexpr (in_registers)
      LoadRowCornerLanes(positions, corners, x);
    else
      for (int d = 0; d < 3; ++d)
        for (int a = 0; a < corner_count; ++a)
          x[d][a] = LoadLanes(&x_memory[d][a][W * h]);
    // Non-interior classes: the stiffness of each spring they can own per lane (interface: and
    // whether any lane has one), and the volume term's lane weights.
    Lanes stiffness[cell_class == CellClass::interior ? 1 : element_spring_count];
    bool evaluated[element_spring_count] = {};
    Lanes volume_weight;
    if constexpr (cell_class != CellClass::interior) {
      const std::array<double, 3> shares = SpringShares(constants);
      Unrolled(std::make_integer_sequence<int, element_spring_count>{}, [&](auto s) MSS_KERNEL_LAMBDA {
        if constexpr (!OwnableWithLowFaces(element_springs[s], low_faces)) return;
        if constexpr (cell_class == CellClass::interface) {
          const double *values = spring_stiffness + B * s + W * h;
          stiffness[s] = LoadLanes(values);
          for (int c = 0; c < W; ++c)
            evaluated[s] |= values[c] != 0;
        } else
          stiffness[s] = LoadByteLanes(multiplicity + B * s + W * h) * shares[(int)element_springs[s].kind];
      });
      for (int c = 0; c < W; ++c)
        volume_weight[c] = W * h + c >= first_lane ? 1.0 : 0.0;
    }
    const Lanes *weight = cell_class == CellClass::interior || first_lane == 0 ? nullptr : &volume_weight;
    BatchScales scales;
    Lanes batch_energies[2] = {Broadcast(0.0), Broadcast(0.0)};
    if (pressure)
      ComputeBatchScales<cell_class, low_faces, with_energy, true>(
          constants, x, stiffness, evaluated, LoadLanes(given + W * h), weight, scales, batch_energies);
    else
      ComputeBatchScales<cell_class, low_faces, with_energy, false>(
          constants, x, stiffness, evaluated, Broadcast(0.0), weight, scales, batch_energies);
    if constexpr (with_energy)
      for (int c = 0; c < W; ++c)
        if (W * h + c >= first_lane && W * h + c < last_lane) {
          energies[0] += batch_energies[0][c];
          energies[1] += batch_energies[1][c];
        }
    for (int d = 0; d < 3; ++d) {
      Lanes f[corner_count];
      ComponentForces<cell_class, low_faces>(x, d, scales, evaluated, constants.has_volume_correction, f);
      if constexpr (in_registers)
        RowSumLanes(f, d, row_sums);
      else
        for (int a = 0; a < corner_count; ++a)
          StoreLanes(&f_memory[d][a][W * h], f[a]);
    }
  }
  if constexpr (in_registers) AddRowSums(row_sums, forces, corners);
  if constexpr (!in_registers) {
    if constexpr (contiguous)
      AddRowForces(f_memory, forces, corners);
    else
      ScatterForces(f_memory, forces, corners, cells, count);
  }
}

} // namespace MSS_SIMD_NAMESPACE
} // namespace mss

#pragma GCC diagnostic pop
