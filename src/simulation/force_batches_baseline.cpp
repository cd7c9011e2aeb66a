// The hot loop compiled for the baseline instruction set (flags in CMakeLists.txt).
#define MSS_BATCH_FUNCTION AllBatchForcesBaseline
#include "simulation/force_batches_loop.inc"
