// The Verlet formulation's pass over the particles after the force evaluation (verlet.cpp):
//   v += dt M^-1 F,   x = x_h + dt/2 v,   x_h = x + dt/2 v (the next step's midpoint),
// compiled for baseline x86-64 and for AVX-512 and taken with the force kernel's instruction set
// (force_batches.hpp), with the same roundings on both (no multiply-add contraction): the
// results do not depend on the path. On arrays that stay in the caches the baseline loop's speed
// depends on where its code falls in the fetch blocks (1.05 to 1.56 ns per particle-step at
// 64,000 particles, docs/performance.md); the AVX-512 loop runs near the fast end wherever it
// falls.
#pragma once

#include "simulation/force_batches.hpp"

#include <petscsys.h>

namespace mss {

/// The pass's arrays, one value per coordinate.
struct KickAndDriftArrays {
  double step = 0, half = 0; ///< dt, dt / 2
  const PetscScalar *force = nullptr, *inverse_mass = nullptr;
  PetscScalar *velocity = nullptr, *position = nullptr, *midpoint = nullptr;
};

/// The pass over coordinates [begin, end) with the given instruction set.
void KickAndDrift(SimdPath path, PetscInt begin, PetscInt end, const KickAndDriftArrays &arrays);

// One per compiled path (kick_and_drift_<path>.cpp).
void KickAndDriftBaseline(PetscInt begin, PetscInt end, const KickAndDriftArrays &arrays);
void KickAndDriftAvx512(PetscInt begin, PetscInt end, const KickAndDriftArrays &arrays);

} // namespace mss
