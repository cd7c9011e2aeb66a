// The default time integrator of a dynamic scene. Velocity Verlet's stable step is bounded by
// the fastest waves of the lattice, the pressure waves, whose speed grows without bound as nu ->
// 1/2; implicit_volume's by the springs alone (the shear modulus), whatever nu, at the price of
// a pressure solve per step (about 2.5 Verlet steps on the 1,000-cell tissue sample, see
// docs/performance.md). Without ts_type a scene gets implicit_volume when its default step is at
// least implicit_volume_step_ratio times Verlet's and no face's prescribed displacement is applied
// within pressure_wave_crossings crossings of the body by a pressure wave (such loading excites the
// pressure waves implicit_volume does not carry: docs/validation.md), else Verlet.
#pragma once

#include "io/scene.hpp"
#include "model/material.hpp"

#include <string>
#include <vector>

namespace mss {

/// The default step of an explicit method as a fraction of its estimated stable step: Verlet
/// 0.5, implicit_volume 0.9 (its measured limit is above 1.35 times the estimate at nu = 0.4999).
constexpr double verlet_step_fraction = 0.5;
constexpr double implicit_volume_step_fraction = 0.9;
/// implicit_volume with a frictional tool (the contact implicit, its stiffness not in the
/// estimate): the grasp scene (runs/tools/grasp.yaml, mu = 0.5) keeps its grip as with small steps
/// up to 0.53 of the estimate (squeeze force 4.96 N at 0.36 s, as at 0.19), holds it with 4.6 N at
/// 0.65 and loses it at 0.75 (the body slips out): the stick springs and the pressure projection
/// are solved one after the other, not together.
constexpr double implicit_volume_friction_step_fraction = 0.5;
/// The step ratio from which implicit_volume is the default.
constexpr double implicit_volume_step_ratio = 3.0;
/// A displacement ramp shorter than this many pressure-wave crossings of the body keeps Verlet.
constexpr double pressure_wave_crossings = 10.0;

/// Whether the volume term can be treated implicitly (kappa > 0: nu > 1/4, volume correction on)
/// in every material.
bool CanTreatVolumeImplicitly(const std::vector<ElementConstants> &materials);

/// The ratio of implicit_volume's default step to Verlet's for these materials (0 when the volume
/// term cannot be implicit).
double ImplicitVolumeStepRatio(const std::vector<ElementConstants> &materials);

/// The TS type without -ts_type, and why (for summary.json's integrator_choice). constants and
/// materials: one per label.
std::string DefaultIntegrator(const std::vector<ElementConstants> &constants,
                              const std::vector<Material> &materials, const Scene &scene,
                              std::string &reason);

} // namespace mss
