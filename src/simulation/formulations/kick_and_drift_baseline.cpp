// The Verlet pass compiled for the baseline instruction set (kick_and_drift.hpp).
#define MSS_KICK_AND_DRIFT_FUNCTION KickAndDriftBaseline
#include "simulation/formulations/kick_and_drift_loop.inc"
