// The vector type of the explicit hot loop (model/batched_forces.hpp) and its data movement: a
// batch of cell_batch cells is processed in sub-batches of lane_width lanes, one register of the
// instruction set the code is compiled for (8 doubles with AVX-512, 4 with AVX2, 2 with SSE2).
// GCC's vector extension, so that one source serves every instruction set; no MPI, no PETSc.
#pragma once

#include "model/simd_namespace.hpp"

#include <cmath>
#include <cstring>
#include <type_traits>
#include <utility>
#if defined(__AVX512F__) || defined(__AVX__) || defined(__SSE2__)
#include <immintrin.h>
#endif

// Lanes never cross a call (everything the kernel uses is inlined into it), so the ABI of passing
// them, which depends on the instruction set, does not matter: -Wpsabi is off in this header and
// in batched_forces.hpp, not beyond.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

namespace mss {
inline namespace MSS_SIMD_NAMESPACE {

/// Cells per batch: eight doubles fill an AVX-512 register (two AVX2 registers).
constexpr int cell_batch = 8;

#if defined(__AVX512F__)
constexpr int lane_width = 8;
#elif defined(__AVX__)
constexpr int lane_width = 4;
#else
constexpr int lane_width = 2;
#endif
static_assert(cell_batch % lane_width == 0, "a batch is a whole number of registers");

/// One register of lanes, a cell of the (sub-)batch each.
using Lanes = double __attribute__((vector_size(lane_width * sizeof(double))));
/// The kernel's helpers are inlined whatever the compiler's size heuristics say: inlined, the
/// arrays of lanes they share can stay in registers; called, they go through memory.
#define MSS_KERNEL_INLINE inline __attribute__((always_inline))
#define MSS_KERNEL_LAMBDA __attribute__((always_inline))

MSS_KERNEL_INLINE Lanes Broadcast(double value) {
  Lanes lanes;
  for (int c = 0; c < lane_width; ++c)
    lanes[c] = value;
  return lanes;
}
MSS_KERNEL_INLINE Lanes LoadLanes(const double *source) {
  Lanes lanes;
  std::memcpy(&lanes, source, sizeof lanes);
  return lanes;
}
MSS_KERNEL_INLINE void StoreLanes(double *target, Lanes lanes) {
  std::memcpy(target, &lanes, sizeof lanes);
}
/// Lanes from lane_width bytes (spring multiplicities).
MSS_KERNEL_INLINE Lanes LoadByteLanes(const unsigned char *source) {
  using ByteLanes = unsigned char __attribute__((vector_size(lane_width)));
  using IntegerLanes = int __attribute__((vector_size(lane_width * sizeof(int))));
  ByteLanes bytes;
  std::memcpy(&bytes, source, sizeof bytes);
  // through 32-bit integers: zero extension and one vector conversion (direct, GCC converts lane by lane)
  return __builtin_convertvector(__builtin_convertvector(bytes, IntegerLanes), Lanes);
}

/// 1 / sqrt(squared) in every lane. With AVX-512: the 14-bit estimate (vrsqrt14pd) refined by two
/// Newton steps r <- r (3/2 - s r^2 / 2), relative error below about 1e-15, all on the multiply-add
/// units; the square root and the division it replaces were the slowest instructions of the spring
/// loop (AMD Zen 4 runs them at a fraction of the FMA rate). Elsewhere: square root and division.
/// The spring scales take SpringScaleOfSquared (below); this serves their energies.
MSS_KERNEL_INLINE Lanes InverseSquareRoots(Lanes squared) {
#if defined(__AVX512F__)
  const Lanes half_squared = 0.5 * squared;
  Lanes inverse = (Lanes)_mm512_maskz_rsqrt14_pd(0xFF, (__m512d)squared); // (unmasked form warns in GCC 12)
  for (int step = 0; step < 2; ++step)
    inverse = inverse * (1.5 - half_squared * (inverse * inverse));
  return inverse;
#elif defined(__AVX__)
  return (Lanes)_mm256_div_pd(_mm256_set1_pd(1.0), _mm256_sqrt_pd((__m256d)squared));
#elif defined(__SSE2__)
  return (Lanes)_mm_div_pd(_mm_set1_pd(1.0), _mm_sqrt_pd((__m128d)squared));
#else
  Lanes inverse;
  for (int c = 0; c < lane_width; ++c)
    inverse[c] = 1.0 / std::sqrt(squared[c]);
  return inverse;
#endif
}

/// k (1 - L0 / L) in every lane, a spring's scale from its squared length s = L^2 (stiffness k,
/// rest length L0). With AVX-512: from the 14-bit estimate y of 1/L (vrsqrt14pd) and one
/// correction of fourth order, 1/L = y (1 + r/2 + 3/8 r^2 + 5/16 r^3) with r = 1 - s y^2 (|r| <
/// 2^-13: the truncation below 1e-16), folded into the scale as (k - k L0 y) - (k L0 y r) q with
/// q = 1/2 + 3/8 r + 5/16 r^2: 5 dependent operations after y where two Newton steps and the scale
/// take 8. Elsewhere: k (1 - L0 InverseSquareRoots(s)).
MSS_KERNEL_INLINE Lanes SpringScaleOfSquared(Lanes squared, Lanes stiffness, double rest) {
#if defined(__AVX512F__)
  const Lanes y = (Lanes)_mm512_maskz_rsqrt14_pd(0xFF, (__m512d)squared);
  const Lanes r = 1.0 - squared * (y * y);
  const Lanes stiffness_rest = rest * stiffness, scaled = stiffness_rest * y;
  const Lanes q = (0.5 + 0.375 * r) + (r * r) * 0.3125;
  // k - k L0 y as one multiply-add (its product exact: no rounding of k L0 y before the
  // cancellation near rest), not from `scaled`
  return (stiffness - stiffness_rest * y) - (scaled * r) * q;
#else
  return stiffness * (1.0 - rest * InverseSquareRoots(squared));
#endif
}

/// Calls body(std::integral_constant<int, n>) for n = 0 .. N - 1, unrolled at compile time.
template <int... N, typename Body>
MSS_KERNEL_INLINE void Unrolled(std::integer_sequence<int, N...>, Body &&body) {
  (body(std::integral_constant<int, N>{}), ...);
}

#if defined(__AVX512F__)
/// The coordinates of 8 consecutive particles (24 interleaved values from p) as 3 registers.
MSS_KERNEL_INLINE void LoadParticleRow(const double *p, Lanes row[3]) {
  const Lanes a = LoadLanes(p), b = LoadLanes(p + 8), c = LoadLanes(p + 16);
  row[0] = __builtin_shufflevector(__builtin_shufflevector(a, b, 0, 3, 6, 9, 12, 15, 0, 0), c, 0, 1, 2, 3, 4,
                                   5, 10, 13);
  row[1] = __builtin_shufflevector(__builtin_shufflevector(a, b, 1, 4, 7, 10, 13, 0, 0, 0), c, 0, 1, 2, 3, 4,
                                   8, 11, 14);
  row[2] = __builtin_shufflevector(__builtin_shufflevector(a, b, 2, 5, 8, 11, 14, 0, 0, 0), c, 0, 1, 2, 3, 4,
                                   9, 12, 15);
}

/// Adds 3 registers (the components of 8 consecutive particles) to 24 interleaved values at p.
MSS_KERNEL_INLINE void AddToParticleRow(double *p, const Lanes row[3]) {
  const Lanes &x = row[0], &y = row[1], &z = row[2];
  const Lanes first = __builtin_shufflevector(__builtin_shufflevector(x, y, 0, 8, 0, 1, 9, 0, 2, 10), z, 0, 1,
                                              8, 3, 4, 9, 6, 7);
  const Lanes second = __builtin_shufflevector(__builtin_shufflevector(x, y, 0, 3, 11, 0, 4, 12, 0, 5), z, 10,
                                               1, 2, 11, 4, 5, 12, 7);
  const Lanes third = __builtin_shufflevector(__builtin_shufflevector(x, y, 13, 0, 6, 14, 0, 7, 15, 0), z, 0,
                                              13, 2, 3, 14, 5, 6, 15);
  StoreLanes(p, LoadLanes(p) + first);
  StoreLanes(p + 8, LoadLanes(p + 8) + second);
  StoreLanes(p + 16, LoadLanes(p + 16) + third);
}

/// The lanes shifted down by one, `next` entering the top lane: the high corners of a row batch
/// from its low corners.
MSS_KERNEL_INLINE Lanes ShiftDown(Lanes lanes, double next) {
  return __builtin_shufflevector(lanes, Broadcast(next), 1, 2, 3, 4, 5, 6, 7, 8);
}
/// The lanes shifted up by one, zero entering lane 0.
MSS_KERNEL_INLINE Lanes ShiftUp(Lanes lanes) {
  return __builtin_shufflevector(lanes, Broadcast(0.0), 8, 0, 1, 2, 3, 4, 5, 6);
}
#endif

} // namespace MSS_SIMD_NAMESPACE
} // namespace mss

#pragma GCC diagnostic pop
