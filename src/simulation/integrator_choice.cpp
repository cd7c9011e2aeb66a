// The default time integrator of a dynamic scene (see integrator_choice.hpp).
#include "simulation/integrator_choice.hpp"

#include "simulation/formulations/verlet_ts.hpp"
#include "simulation/stable_time_step.hpp"

#include <cstdio>

namespace mss {

bool CanTreatVolumeImplicitly(const ElementConstants &constants) {
  return constants.has_volume_correction && constants.volume_energy_scale > 0;
}

double ImplicitVolumeStepRatio(const ElementConstants &constants) {
  if (!CanTreatVolumeImplicitly(constants)) return 0;
  const double all = MaximumAngularFrequency(constants, true),
               springs = MaximumAngularFrequency(constants, false);
  return (implicit_volume_step_fraction / springs) / (verlet_step_fraction / all);
}

std::string DefaultIntegrator(const ElementConstants &constants, std::string &reason) {
  const double ratio = ImplicitVolumeStepRatio(constants);
  char text[320];
  if (ratio >= implicit_volume_step_ratio) {
    std::snprintf(
        text, sizeof(text),
        "default: implicit_volume, whose step (bounded by the springs, i.e. by shear waves) is %.3g times "
        "velocity Verlet's (bounded by pressure waves), at least %g; ts_type verlet resolves the pressure "
        "waves",
        ratio, implicit_volume_step_ratio);
    reason = text;
    return ts_type_implicit_volume;
  }
  if (ratio > 0)
    std::snprintf(
        text, sizeof(text),
        "default: verlet, since implicit_volume's step would be only %.3g times Verlet's (below %g)", ratio,
        implicit_volume_step_ratio);
  else
    std::snprintf(
        text, sizeof(text),
        "default: verlet (no volume term with kappa > 0 to treat implicitly: nu <= 1/4 or the volume "
        "correction off)");
  reason = text;
  return ts_type_verlet;
}

} // namespace mss
