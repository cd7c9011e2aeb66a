// The Verlet formulation's pass over the particles after the force evaluation (verlet.cpp):
//   v += dt M^-1 F,   x = x_h + dt/2 v,   x_h = x + dt/2 v (the next step's midpoint),
// compiled for baseline x86-64 and for AVX-512 and taken with the force kernel's instruction set
// (force_batches.hpp), with the same roundings on both (no multiply-add contraction): the
// results do not depend on the path; on arrays larger than the caches its streaming form
// (KickAndDriftArrays::particle_inverse_mass). On arrays that stay in the caches the baseline loop's speed
// depends on where its code falls in the fetch blocks (1.05 to 1.56 ns per particle-step at
// 64,000 particles, docs/performance.md); the AVX-512 loop runs near the fast end wherever it
// falls.
#pragma once

#include "simulation/force_batches.hpp"

#include <petscsys.h>

namespace mss {

/// The pass's arrays, one value per coordinate (particle_inverse_mass: one per particle).
struct KickAndDriftArrays {
  double step = 0, half = 0; ///< dt, dt / 2
  const PetscScalar *force = nullptr, *inverse_mass = nullptr;
  /// Arrays larger than the caches: one 1/m per particle (the 3 coordinates' own, read 8 bytes a
  /// particle instead of 24), the positions written by streaming stores (not read again within a
  /// step: their cache lines are neither read before the write nor kept from the force loop).
  /// Null: the pass of arrays that fit the caches.
  const double *particle_inverse_mass = nullptr;
  PetscScalar *velocity = nullptr, *position = nullptr, *midpoint = nullptr;
};

/// The pass over coordinates [0, count), the instruction set `path` where arrays fit the caches.
void KickAndDrift(SimdPath path, PetscInt count, const KickAndDriftArrays &arrays);

// One per compiled path (kick_and_drift_<path>.cpp).
void KickAndDriftBaseline(PetscInt begin, PetscInt end, const KickAndDriftArrays &arrays);
void KickAndDriftAvx512(PetscInt begin, PetscInt end, const KickAndDriftArrays &arrays);

} // namespace mss
