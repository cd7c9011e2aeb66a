// The choice of the hot loop's instruction set (see force_batches.hpp).
#include "simulation/force_batches.hpp"

#include "common/errors.hpp"

#include <cstring>

namespace mss {

namespace {

SimdPath active_path = SimdPath::baseline;
bool path_read = false;

bool Supports(SimdPath path) {
#if defined(MSS_SIMD_DISPATCH)
  __builtin_cpu_init();
  switch (path) {
  case SimdPath::baseline:
    return true;
  case SimdPath::avx2:
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  case SimdPath::avx512:
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
           __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx2") &&
           __builtin_cpu_supports("fma");
  }
  return false;
#else
  return path == SimdPath::baseline;
#endif
}

} // namespace

const char *SimdPathName(SimdPath path) {
  switch (path) {
  case SimdPath::baseline:
    return "baseline";
  case SimdPath::avx2:
    return "avx2";
  case SimdPath::avx512:
    return "avx512";
  }
  return "baseline";
}

SimdPath BestSimdPath() {
  for (SimdPath path : {SimdPath::avx512, SimdPath::avx2})
    if (Supports(path)) return path;
  return SimdPath::baseline;
}

SimdPath ActiveSimdPath() {
  if (!path_read) { // no -simd read (programs other than mss): the best path, detected once
    active_path = BestSimdPath();
    path_read = true;
  }
  return active_path;
}

PetscErrorCode ReadSimdOption(MPI_Comm comm) {
  char name[32] = "auto";
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsGetString(nullptr, nullptr, "-simd", name, sizeof(name), nullptr));
  SimdPath path = BestSimdPath();
  if (std::strcmp(name, "auto") != 0) {
    bool known = false;
    for (SimdPath candidate : {SimdPath::baseline, SimdPath::avx2, SimdPath::avx512})
      if (!std::strcmp(name, SimdPathName(candidate))) path = candidate, known = true;
    PetscCheck(known, comm, PETSC_ERR_USER_INPUT,
               "simd = %s is not a path: give auto, baseline, avx2 or avx512", name);
    PetscCheck(Supports(path), comm, PETSC_ERR_USER_INPUT,
               "simd = %s: this processor or build does not have it (best here: %s); give auto", name,
               SimdPathName(BestSimdPath()));
  }
  active_path = path;
  path_read = true;
  PetscFunctionReturn(PETSC_SUCCESS);
}

void AllBatchForces(SimdPath path, const BatchForceArguments &arguments) {
  switch (path) {
#if defined(MSS_SIMD_DISPATCH)
  case SimdPath::avx512:
    // the same code scheduled for AMD's Zen cores: 2 to 3 % faster there (docs/performance.md)
    static const bool amd = __builtin_cpu_is("amd"); // asked once
    if (amd)
      AllBatchForcesAvx512Zen(arguments);
    else
      AllBatchForcesAvx512(arguments);
    return;
  case SimdPath::avx2:
    AllBatchForcesAvx2(arguments);
    return;
#endif
  default:
    AllBatchForcesBaseline(arguments);
    return;
  }
}

} // namespace mss
