// The inline namespace of the code whose machine instructions depend on the instruction set it is
// compiled for (the batched kernels and the topology constants they use). The explicit hot loop
// is compiled several times with different instruction sets (simulation/force_batches.hpp);
// without distinct names the linker would keep one copy of each inline function or template for
// all of them, and a baseline processor could run an AVX-512 copy.
#pragma once

#if defined(MSS_SIMD_NAMESPACE)
// set by the translation unit: another tuning of an instruction set (force_batches_avx512_zen.cpp)
#elif defined(__AVX512F__)
#define MSS_SIMD_NAMESPACE simd_avx512
#elif defined(__AVX2__)
#define MSS_SIMD_NAMESPACE simd_avx2
#else
#define MSS_SIMD_NAMESPACE simd_baseline
#endif
