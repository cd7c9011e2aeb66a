// The hot loop compiled for the avx512 instruction set and scheduled for AMD's Zen cores
// (flags in CMakeLists.txt; taken on AMD processors, force_batches.cpp), in a namespace of its
// own so that its inline functions and templates are not merged with the generic AVX-512 ones.
#define MSS_SIMD_NAMESPACE simd_avx512_zen
#define MSS_BATCH_FUNCTION AllBatchForcesAvx512Zen
#include "simulation/force_batches_loop.inc"
