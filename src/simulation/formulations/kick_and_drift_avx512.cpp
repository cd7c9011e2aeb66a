// The Verlet pass compiled for AVX-512, without multiply-add contraction (flags in CMakeLists.txt).
#define MSS_KICK_AND_DRIFT_FUNCTION KickAndDriftAvx512
#include "simulation/formulations/kick_and_drift_loop.inc"
