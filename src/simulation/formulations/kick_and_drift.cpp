// The Verlet pass's choice of instruction set (kick_and_drift.hpp).
#include "simulation/formulations/kick_and_drift.hpp"

namespace mss {

void KickAndDrift(SimdPath path, PetscInt begin, PetscInt end, const KickAndDriftArrays &arrays) {
#if defined(MSS_SIMD_DISPATCH)
  if (path == SimdPath::avx512) return KickAndDriftAvx512(begin, end, arrays);
#endif
  KickAndDriftBaseline(begin, end, arrays);
}

} // namespace mss
