// The hot loop compiled for the avx2 instruction set (flags in CMakeLists.txt).
#define MSS_BATCH_FUNCTION AllBatchForcesAvx2
#include "simulation/force_batches_loop.inc"
