// The Verlet pass's choice of instruction set (kick_and_drift.hpp), and its streaming form for
// arrays larger than the caches.
#include "simulation/formulations/kick_and_drift.hpp"

#include <cstdint>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace mss {

namespace {

// The pass over coordinates [0, n), the same arithmetic, the positions by streaming stores, 2
// particles (6 coordinates) at a time with one 1/m per particle; returns where it stopped (the
// last odd particle is left to the plain pass).
PetscInt KickAndDriftStreaming(PetscInt n, const KickAndDriftArrays &a) {
  PetscInt q = 0;
#if defined(__SSE2__)
  if ((std::uintptr_t)a.position % 16 != 0) return 0; // PETSc's arrays are aligned: not expected
  const __m128d steps = _mm_set1_pd(a.step), halves = _mm_set1_pd(a.half);
  for (PetscInt p = 0; 3 * (p + 2) <= n; p += 2, q += 6) {
    const __m128d pair = _mm_loadu_pd(a.particle_inverse_mass + p); // 1/m of particles p, p + 1
    const __m128d inverse_masses[3] = {_mm_unpacklo_pd(pair, pair), pair, _mm_unpackhi_pd(pair, pair)};
    for (int c = 0; c < 3; ++c) {
      const PetscInt r = q + 2 * c;
      const __m128d v =
          _mm_add_pd(_mm_loadu_pd(a.velocity + r),
                     _mm_mul_pd(_mm_mul_pd(steps, _mm_loadu_pd(a.force + r)), inverse_masses[c]));
      const __m128d x = _mm_add_pd(_mm_loadu_pd(a.midpoint + r), _mm_mul_pd(halves, v));
      _mm_storeu_pd(a.velocity + r, v);
      _mm_stream_pd(a.position + r, x);
      _mm_storeu_pd(a.midpoint + r, _mm_add_pd(x, _mm_mul_pd(halves, v)));
    }
  }
  _mm_sfence();
#endif
  return q;
}

} // namespace

void KickAndDrift(SimdPath path, PetscInt count, const KickAndDriftArrays &arrays) {
  const PetscInt done = arrays.particle_inverse_mass ? KickAndDriftStreaming(count, arrays) : 0;
#if defined(MSS_SIMD_DISPATCH)
  if (path == SimdPath::avx512) return KickAndDriftAvx512(done, count, arrays);
#endif
  KickAndDriftBaseline(done, count, arrays);
}

} // namespace mss
