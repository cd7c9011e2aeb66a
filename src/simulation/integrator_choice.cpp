// The default time integrator of a dynamic scene (see integrator_choice.hpp).
#include "simulation/integrator_choice.hpp"

#include "simulation/formulations/verlet_ts.hpp"
#include "simulation/stable_time_step.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace mss {

bool CanTreatVolumeImplicitly(const std::vector<ElementConstants> &materials) {
  return std::all_of(materials.begin(), materials.end(), [](const ElementConstants &constants) {
    return constants.has_volume_correction && constants.volume_energy_scale > 0;
  });
}

double ImplicitVolumeStepRatio(const std::vector<ElementConstants> &constants) {
  if (!CanTreatVolumeImplicitly(constants)) return 0;
  const double all = MaximumAngularFrequency(constants, true),
               springs = MaximumAngularFrequency(constants, false);
  return (implicit_volume_step_fraction / springs) / (verlet_step_fraction / all);
}

namespace {

// The shortest time over which a face's prescribed displacement is applied (0: at once), or a
// negative value when no face prescribes one.
double ShortestDisplacementRamp(const Scene &scene) {
  double shortest = -1;
  for (const FaceCondition &face : scene.faces)
    if (face.kind != FaceKind::free && face.displacement.norm() > 0)
      shortest = shortest < 0 ? face.ramp : std::min(shortest, face.ramp);
  return shortest;
}

} // namespace

std::string DefaultIntegrator(const std::vector<ElementConstants> &constants,
                              const std::vector<Material> &materials, const Scene &scene,
                              std::string &reason) {
  const double ratio = ImplicitVolumeStepRatio(constants);
  char text[400];
  const double size = scene.spacing * (double)*std::max_element(scene.cells.begin(), scene.cells.end());
  double pressure_wave_speed = 0; // of the fastest material
  for (const Material &m : materials)
    pressure_wave_speed =
        std::max(pressure_wave_speed, std::sqrt((LameLambda(m) + 2 * LameMu(m)) / m.density));
  const double crossing = size / pressure_wave_speed;
  const double ramp = ShortestDisplacementRamp(scene);
  if (ratio >= implicit_volume_step_ratio && ramp >= 0 && ramp < pressure_wave_crossings * crossing) {
    std::snprintf(
        text, sizeof(text),
        "default: verlet: a face's displacement is applied over %.3g s, within %g crossings of the body by "
        "a pressure wave (%.3g s each), so the pressure waves matter and implicit_volume (%.3g times "
        "Verlet's step) would damp them",
        ramp, pressure_wave_crossings, crossing, ratio);
    reason = text;
    return ts_type_verlet;
  }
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
