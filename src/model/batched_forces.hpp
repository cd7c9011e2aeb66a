// The spring and volume-correction forces of a batch of cells at once, in structure-of-arrays
// form (corner, lane) so that the compiler vectorizes every operation across the cells of the
// batch: the explicit time step's hot loop. Same physics as spring_element.hpp and
// volume_element.hpp (tested against them); no MPI, no PETSc.
#pragma once

#include "model/element_topology.hpp"
#include "model/material.hpp"

#include <array>
#include <cmath>

namespace mss {

/// Cells per batch: eight doubles fill an AVX-512 register (two AVX2 registers).
constexpr int cell_batch = 8;

/// Each spring of the lattice is evaluated once per force evaluation, by the cell that owns it:
/// the existing cell of lowest id among the up to 4 cells sharing it, with the stiffness summed
/// over all of them. An interior cell (all 26 neighbours exist) owns the 13 springs of
/// interior_springs with bulk stiffness (ke, kf, kc); any other cell carries a multiplicity per
/// spring: the number of existing cells sharing it, 0 when another cell owns it. The volume term
/// is per cell as before. This halves the spring work of the hot loop (13 instead of 28 springs
/// per cell) without changing the sum (spring_element.hpp stays the per-cell reference).
enum class CellClass { interior, boundary };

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
template <CellClass cell_class, bool with_energy, typename Index>
inline void AddBatchForces(const ElementConstants &constants, const double *positions, const Index *corners,
                           const Index *cells, int count, const unsigned char *multiplicity, double *forces,
                           double energies[2]) {
  constexpr int B = cell_batch;
  alignas(64) double x[3][corner_count][B], f[3][corner_count][B];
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
#pragma omp simd
    for (int c = 0; c < B; ++c) {
      const double dx = x[0][j][c] - x[0][i][c], dy = x[1][j][c] - x[1][i][c], dz = x[2][j][c] - x[2][i][c];
      const double length = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double stretch = length - rest;
      if constexpr (with_energy) spring_energy[c] += 0.5 * stiffness[c] * stretch * stretch;
      const double scale = stiffness[c] * stretch / length;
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
        const unsigned char m = c < count ? multiplicity[element_spring_count * c + s] : 0;
        stiffness[c] = m * shares[(int)spring.kind];
        any |= m != 0;
      }
      if (any) add_spring(spring, stiffness);
    }
  }
  if (constants.has_volume_correction) {
#pragma omp simd
    for (int c = 0; c < B; ++c) {
      double e[3][3]; // averaged edge vectors: e[axis][component]
      for (int axis = 0; axis < 3; ++axis)
        for (int d = 0; d < 3; ++d) {
          double sum = 0;
          for (int a = 0; a < corner_count; ++a)
            sum += CornerSide(a, axis) * x[d][a][c];
          e[axis][d] = 0.25 * sum;
        }
      const double yz[3] = {e[1][1] * e[2][2] - e[1][2] * e[2][1], e[1][2] * e[2][0] - e[1][0] * e[2][2],
                            e[1][0] * e[2][1] - e[1][1] * e[2][0]};
      const double zx[3] = {e[2][1] * e[0][2] - e[2][2] * e[0][1], e[2][2] * e[0][0] - e[2][0] * e[0][2],
                            e[2][0] * e[0][1] - e[2][1] * e[0][0]};
      const double xy[3] = {e[0][1] * e[1][2] - e[0][2] * e[1][1], e[0][2] * e[1][0] - e[0][0] * e[1][2],
                            e[0][0] * e[1][1] - e[0][1] * e[1][0]};
      const double change = e[0][0] * yz[0] + e[0][1] * yz[1] + e[0][2] * yz[2] - constants.rest_volume;
      if constexpr (with_energy) volume_energy[c] = 0.5 * constants.volume_energy_scale * change * change;
      const double scale = -0.25 * constants.volume_energy_scale * change;
      for (int a = 0; a < corner_count; ++a)
        for (int d = 0; d < 3; ++d)
          f[d][a][c] +=
              scale * (CornerSide(a, 0) * yz[d] + CornerSide(a, 1) * zx[d] + CornerSide(a, 2) * xy[d]);
    }
  }
  for (int c = 0; c < count; ++c) {
    if constexpr (with_energy) {
      energies[0] += spring_energy[c];
      energies[1] += volume_energy[c];
    }
    for (int a = 0; a < corner_count; ++a) {
      double *target = forces + 3 * corners[8 * cells[c] + a];
      target[0] += f[0][a][c], target[1] += f[1][a][c], target[2] += f[2][a][c];
    }
  }
}

} // namespace mss
