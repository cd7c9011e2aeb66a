// The Verlet pass (kick_and_drift.hpp), included by each kick_and_drift_<path>.cpp with the
// function name MSS_KICK_AND_DRIFT_FUNCTION and compiled with that path's instruction set.
#include "simulation/formulations/kick_and_drift.hpp"

namespace mss {

void MSS_KICK_AND_DRIFT_FUNCTION(PetscInt begin, PetscInt end, const KickAndDriftArrays &a) {
  const double step = a.step, half = a.half;
  const PetscScalar *__restrict force = a.force, *__restrict inverse_mass = a.inverse_mass;
  PetscScalar *__restrict velocity = a.velocity, *__restrict position = a.position,
                          *__restrict midpoint = a.midpoint;
  for (PetscInt q = begin; q < end; ++q) {
    velocity[q] += step * force[q] * inverse_mass[q];
    position[q] = midpoint[q] + half * velocity[q];
    midpoint[q] = position[q] + half * velocity[q]; // the next step's midpoint
  }
}

} // namespace mss
