// The machine's measured peak on one core, for the limit analysis of the explicit step
// (docs/performance.md): double-precision multiply-add throughput with 512-bit and 256-bit vectors
// (12 independent accumulator chains, enough to cover the FMA latency) and the memory bandwidth of
// a STREAM-like triad a = b + s c on arrays of N doubles each (N = 2^22: 96 MiB, beyond the caches;
// -n smaller to measure a cache level). Prints GFlop/s and GB/s; asserts nothing.
//   build-native/mss-machine-peak [-n N] [-repeat R]
#include <immintrin.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace {

double Seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// 12 independent chains a = a x + y; returns GFlop/s (2 flops per lane per multiply-add). The
// accumulators are 12 named variables with different start values, not an array: at -O2 GCC
// keeps an array in memory, and the loop then measures the latency of a store and a load, not the
// multiply-add units (a third of the peak on this machine); equal start values would let it merge
// the chains into one.
#define MSS_FMA_RATE(NAME, TARGET, VECTOR, LANES, SET, FMA, ADD)                                             \
  __attribute__((target(TARGET))) double NAME(long iterations) {                                             \
    const VECTOR x = SET(1.0000001), y = SET(0.9999999);                                                     \
    VECTOR a0 = SET(0.0), a1 = SET(0.1), a2 = SET(0.2), a3 = SET(0.3), a4 = SET(0.4), a5 = SET(0.5),         \
           a6 = SET(0.6), a7 = SET(0.7), a8 = SET(0.8), a9 = SET(0.9), a10 = SET(1.0), a11 = SET(1.1);       \
    const double start = Seconds();                                                                          \
    for (long i = 0; i < iterations; ++i) {                                                                  \
      a0 = FMA(a0, x, y), a1 = FMA(a1, x, y), a2 = FMA(a2, x, y), a3 = FMA(a3, x, y);                        \
      a4 = FMA(a4, x, y), a5 = FMA(a5, x, y), a6 = FMA(a6, x, y), a7 = FMA(a7, x, y);                        \
      a8 = FMA(a8, x, y), a9 = FMA(a9, x, y), a10 = FMA(a10, x, y), a11 = FMA(a11, x, y);                    \
    }                                                                                                        \
    const double seconds = Seconds() - start;                                                                \
    const VECTOR sum = ADD(ADD(ADD(ADD(a0, a1), ADD(a2, a3)), ADD(ADD(a4, a5), ADD(a6, a7))),                \
                           ADD(ADD(a8, a9), ADD(a10, a11)));                                                 \
    alignas(64) double lanes[LANES];                                                                         \
    std::memcpy(lanes, &sum, sizeof(sum));                                                                   \
    volatile double sink = lanes[0];                                                                         \
    (void)sink;                                                                                              \
    return 2.0 * LANES * 12 * iterations / seconds * 1e-9;                                                   \
  }
MSS_FMA_RATE(Fma512, "avx512f", __m512d, 8, _mm512_set1_pd, _mm512_fmadd_pd, _mm512_add_pd)
MSS_FMA_RATE(Fma256, "avx2,fma", __m256d, 4, _mm256_set1_pd, _mm256_fmadd_pd, _mm256_add_pd)

double Triad(long n, int repeat) {
  std::vector<double> a(n, 0.0), b(n, 1.0), c(n, 2.0);
  double best = 1e30;
  for (int r = 0; r < repeat; ++r) {
    const double start = Seconds();
#pragma omp simd
    for (long i = 0; i < n; ++i)
      a[i] = b[i] + 1.5 * c[i];
    best = std::min(best, Seconds() - start);
  }
  volatile double sink = a[n / 2];
  (void)sink;
  return 3.0 * 8 * n / best * 1e-9;
}

} // namespace

int main(int argc, char **argv) {
  long n = 1L << 22;
  int repeat = 20;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "-n")) n = std::atol(argv[i + 1]);
    if (!std::strcmp(argv[i], "-repeat")) repeat = std::atoi(argv[i + 1]);
  }
  __builtin_cpu_init();
  const long iterations = 50000000;
  if (__builtin_cpu_supports("avx512f")) std::printf("fma_512bit_gflops %.2f\n", Fma512(iterations));
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))
    std::printf("fma_256bit_gflops %.2f\n", Fma256(iterations));
  std::printf("triad_gbytes_per_s %.2f (n = %ld doubles per array)\n", Triad(n, repeat), n);
  return 0;
}
