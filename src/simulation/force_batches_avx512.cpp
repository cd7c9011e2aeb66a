// The hot loop compiled for the avx512 instruction set (flags in CMakeLists.txt).
#define MSS_BATCH_FUNCTION AllBatchForcesAvx512
#include "simulation/force_batches_loop.inc"
