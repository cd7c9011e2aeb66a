// The spring and volume-correction forces of a batch of cells at once, in structure-of-arrays
// form (corner, lane) so that the compiler vectorizes every operation across the cells of the
// batch: the explicit time step's hot loop. Same physics as spring_element.hpp and
// volume_element.hpp (tested against them); no MPI, no PETSc.
#pragma once

#include "model/simd_namespace.hpp"

#include "model/element_topology.hpp"
#include "model/material.hpp"

#include <array>
#include <cmath>
#include <type_traits>
#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace mss {
inline namespace MSS_SIMD_NAMESPACE {

/// Cells per batch: eight doubles fill an AVX-512 register (two AVX2 registers).
constexpr int cell_batch = 8;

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
/// row along i whose corner a is local particle corners[8 cells[0] + a] + c for cell c (runs of
/// owned particles in lattice order): corners 2r and 2r + 1 then form a row of 9 consecutive
/// particles, loaded and stored with vector instructions instead of 24 scalar moves per cell.
enum class BatchLayout { gathered, contiguous };

/// inverse[c] = 1 / sqrt(squared[c]) for the cell_batch lanes. With AVX-512: the 14-bit estimate
/// (vrsqrt14pd) refined by two Newton steps r <- r (3/2 - s r^2 / 2), relative error below about
/// 1e-15, all on the multiply-add units; the square root and the division it replaces were the
/// slowest instructions of the spring loop (AMD Zen 4 runs them at a fraction of the FMA rate).
/// Elsewhere: the library square root and a division.
inline void InverseSquareRoots(const double *squared, double *inverse) {
#if defined(__AVX512F__)
  static_assert(cell_batch == 8, "one AVX-512 register per batch");
  const __m512d s = _mm512_load_pd(squared), half = _mm512_set1_pd(0.5), three_halves = _mm512_set1_pd(1.5);
  const __m512d half_s = _mm512_mul_pd(half, s);
  __m512d r = _mm512_maskz_rsqrt14_pd(0xFF, s); // (the unmasked form warns under GCC 12)
  for (int step = 0; step < 2; ++step)
    r = _mm512_mul_pd(r, _mm512_fnmadd_pd(half_s, _mm512_mul_pd(r, r), three_halves));
  _mm512_store_pd(inverse, r);
#else
#pragma omp simd
  for (int c = 0; c < cell_batch; ++c)
    inverse[c] = 1.0 / std::sqrt(squared[c]);
#endif
}

/// Stiffness share of one cell for each spring kind (ke/4, kf/2, kc), indexed by SpringKind.
inline std::array<double, 3> SpringShares(const ElementConstants &constants) {
  return {constants.edge_stiffness, constants.face_stiffness, constants.inner_stiffness};
}
inline std::array<double, 3> RestLengths(const ElementConstants &constants) {
  return {constants.edge_length, constants.face_length, constants.inner_length};
}

/// Adds the forces of `count` (<= cell_batch) cells to `forces`, and, when with_energy, their
/// spring and volume energies to energies[0] and energies[1]. Cell c of the batch is local cell
/// cells[c], with corner a at local particle corners[8 cells[c] + a]; positions and forces hold 3
/// values per local particle. Boundary batches read multiplicity[element_spring_count c + s].
/// pressure, when not null, holds a pressure per local cell that replaces the volume term's own
/// scale (V - V0): the force on corner a is then -pressure dV/dP_a (the implicit-volume
/// integrator's explicit part; energies stay those of the state). Interface batches read the
/// stiffness of spring s of cell c at spring_stiffness[element_spring_count c + s] (0: not owned).
template <CellClass cell_class, bool with_energy, typename Index, BatchLayout layout = BatchLayout::gathered>
inline void AddBatchForces(const ElementConstants &constants, const double *positions, const Index *corners,
                           const Index *cells, int count, const unsigned char *multiplicity, double *forces,
                           double energies[2], const double *pressure = nullptr,
                           const double *spring_stiffness = nullptr) {
  constexpr int B = cell_batch;
  alignas(64) double x[3][corner_count][B], f[3][corner_count][B];
  if constexpr (layout == BatchLayout::contiguous) {
    // Corners 2r and 2r + 1 (low and high i) of the row batch are the B + 1 consecutive
    // particles starting at the low corner of the first cell: one load of each such row.
    for (int r = 0; r < corner_count / 2; ++r) {
      const double *p = positions + 3 * corners[8 * cells[0] + 2 * r];
      alignas(64) double row[3][B + 1];
#pragma omp simd
      for (int n = 0; n <= B; ++n)
        row[0][n] = p[3 * n], row[1][n] = p[3 * n + 1], row[2][n] = p[3 * n + 2];
      for (int d = 0; d < 3; ++d)
#pragma omp simd
        for (int c = 0; c < B; ++c)
          x[d][2 * r][c] = row[d][c], x[d][2 * r + 1][c] = row[d][c + 1];
    }
  } else
    for (int c = 0; c < B; ++c) {
      const Index cell = cells[c < count ? c : 0]; // pad with copies of the first cell, results dropped
      for (int a = 0; a < corner_count; ++a) {
        const double *p = positions + 3 * corners[8 * cell + a];
        x[0][a][c] = p[0], x[1][a][c] = p[1], x[2][a][c] = p[2];
      }
    }
  for (int d = 0; d < 3; ++d)
    for (int a = 0; a < corner_count; ++a)
      for (int c = 0; c < B; ++c)
        f[d][a][c] = 0;
  alignas(64) double spring_energy[B] = {}, volume_energy[B] = {};
  const std::array<double, 3> shares = SpringShares(constants), rests = RestLengths(constants);
  auto add_spring = [&](const ElementSpring &spring, const double *stiffness) {
    const double rest = rests[(int)spring.kind];
    const int i = spring.first, j = spring.second;
    alignas(64) double squared[B], inverse[B];
#pragma omp simd
    for (int c = 0; c < B; ++c) {
      const double dx = x[0][j][c] - x[0][i][c], dy = x[1][j][c] - x[1][i][c], dz = x[2][j][c] - x[2][i][c];
      squared[c] = dx * dx + dy * dy + dz * dz;
    }
    InverseSquareRoots(squared, inverse);
#pragma omp simd
    for (int c = 0; c < B; ++c) {
      const double dx = x[0][j][c] - x[0][i][c], dy = x[1][j][c] - x[1][i][c], dz = x[2][j][c] - x[2][i][c];
      if constexpr (with_energy) {
        const double stretch = squared[c] * inverse[c] - rest;
        spring_energy[c] += 0.5 * stiffness[c] * stretch * stretch;
      }
      const double scale = stiffness[c] * (1.0 - rest * inverse[c]); // k (L - L0) / L
      f[0][i][c] += scale * dx, f[1][i][c] += scale * dy, f[2][i][c] += scale * dz;
      f[0][j][c] -= scale * dx, f[1][j][c] -= scale * dy, f[2][j][c] -= scale * dz;
    }
  };
  if constexpr (cell_class == CellClass::interior) {
    constexpr double sharing[3] = {4, 2, 1}; // cells sharing an edge, a face diagonal, an inner diagonal
    for (const int s : interior_springs) {
      const ElementSpring &spring = element_springs[s];
      alignas(64) double stiffness[B];
      for (int c = 0; c < B; ++c)
        stiffness[c] = sharing[(int)spring.kind] * shares[(int)spring.kind];
      add_spring(spring, stiffness);
    }
  } else {
    for (int s = 0; s < element_spring_count; ++s) {
      const ElementSpring &spring = element_springs[s];
      alignas(64) double stiffness[B];
      bool any = false;
      for (int c = 0; c < B; ++c) {
        if constexpr (cell_class == CellClass::interface)
          stiffness[c] = c < count ? spring_stiffness[element_spring_count * c + s] : 0.0;
        else
          stiffness[c] =
              c < count ? multiplicity[element_spring_count * c + s] * shares[(int)spring.kind] : 0.0;
        any |= stiffness[c] != 0;
      }
      if (any) add_spring(spring, stiffness);
    }
  }
  // The volume term, with the cells' own pressure s (V - V0) or the given one (a template flag, so
  // that the vector loop has no branch).
  alignas(64) double given[B] = {};
  if (pressure)
    for (int c = 0; c < B; ++c)
      given[c] = pressure[layout == BatchLayout::contiguous ? cells[0] + c : cells[c < count ? c : 0]];
  const auto add_volume = [&](auto with_given_pressure) {
    constexpr bool from_given = decltype(with_given_pressure)::value;
#pragma omp simd
    for (int c = 0; c < B; ++c) {
      // Averaged edge vectors e[axis][component] by a butterfly over the corners (a = i + 2 j + 4 k):
      // sums and differences along i, then along j and k.
      double e[3][3];
      for (int d = 0; d < 3; ++d) {
        double v[corner_count];
        for (int a = 0; a < corner_count; ++a)
          v[a] = x[d][a][c];
        const double p0 = v[1] + v[0], p1 = v[3] + v[2], p2 = v[5] + v[4], p3 = v[7] + v[6];
        const double m0 = v[1] - v[0], m1 = v[3] - v[2], m2 = v[5] - v[4], m3 = v[7] - v[6];
        e[0][d] = 0.25 * ((m0 + m1) + (m2 + m3));
        e[1][d] = 0.25 * ((p1 - p0) + (p3 - p2));
        e[2][d] = 0.25 * ((p2 + p3) - (p0 + p1));
      }
      const double yz[3] = {e[1][1] * e[2][2] - e[1][2] * e[2][1], e[1][2] * e[2][0] - e[1][0] * e[2][2],
                            e[1][0] * e[2][1] - e[1][1] * e[2][0]};
      const double zx[3] = {e[2][1] * e[0][2] - e[2][2] * e[0][1], e[2][2] * e[0][0] - e[2][0] * e[0][2],
                            e[2][0] * e[0][1] - e[2][1] * e[0][0]};
      const double xy[3] = {e[0][1] * e[1][2] - e[0][2] * e[1][1], e[0][2] * e[1][0] - e[0][0] * e[1][2],
                            e[0][0] * e[1][1] - e[0][1] * e[1][0]};
      const double change = e[0][0] * yz[0] + e[0][1] * yz[1] + e[0][2] * yz[2] - constants.rest_volume;
      if constexpr (with_energy) volume_energy[c] = 0.5 * constants.volume_energy_scale * change * change;
      const double scale = -0.25 * (from_given ? given[c] : constants.volume_energy_scale * change);
      // Force on corner a: scale (s_i yz + s_j zx + s_k xy) with the corner's sides s = +-1, by the
      // same butterfly backwards.
      for (int d = 0; d < 3; ++d) {
        const double u = scale * yz[d], v = scale * zx[d], w = scale * xy[d];
        const double plus = u + v, minus = u - v; // s_i = s_j, s_i = -s_j
        const double ppp = plus + w, ppm = plus - w, pmp = minus + w, pmm = minus - w;
        f[d][7][c] += ppp, f[d][3][c] += ppm, f[d][5][c] += pmp, f[d][1][c] += pmm; // s_i = +1
        f[d][0][c] -= ppp, f[d][4][c] -= ppm, f[d][2][c] -= pmp, f[d][6][c] -= pmm; // s_i = -1
      }
    }
  };
  if (constants.has_volume_correction) {
    if (pressure)
      add_volume(std::true_type{});
    else
      add_volume(std::false_type{});
  }
  if constexpr (with_energy)
    for (int c = 0; c < count; ++c) {
      energies[0] += spring_energy[c];
      energies[1] += volume_energy[c];
    }
  if constexpr (layout == BatchLayout::contiguous) {
    // Sum the low and high corners of each row first, then one read-modify-write per particle:
    // storing corner 2r and then loading the overlapping corner 2r + 1, shifted by one particle,
    // would stall on store-to-load forwarding.
    for (int r = 0; r < corner_count / 2; ++r) {
      alignas(64) double row[3][B + 1];
      for (int d = 0; d < 3; ++d) {
        row[d][0] = f[d][2 * r][0];
#pragma omp simd
        for (int c = 1; c < B; ++c)
          row[d][c] = f[d][2 * r][c] + f[d][2 * r + 1][c - 1];
        row[d][B] = f[d][2 * r + 1][B - 1];
      }
      double *target = forces + 3 * corners[8 * cells[0] + 2 * r];
#pragma omp simd
      for (int n = 0; n <= B; ++n)
        target[3 * n] += row[0][n], target[3 * n + 1] += row[1][n], target[3 * n + 2] += row[2][n];
    }
    return;
  }
  for (int c = 0; c < count; ++c) {
    for (int a = 0; a < corner_count; ++a) {
      double *target = forces + 3 * corners[8 * cells[c] + a];
      target[0] += f[0][a][c], target[1] += f[1][a][c], target[2] += f[2][a][c];
    }
  }
}

} // namespace MSS_SIMD_NAMESPACE
} // namespace mss
