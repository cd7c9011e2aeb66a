#include "simulation/simulation.hpp"
namespace mss {
PetscErrorCode RunDynamic(Simulation &s) {
  PetscFunctionBeginUser;
  SETERRQ(s.Comm(), PETSC_ERR_SUP, "dynamic problems are not implemented yet");
}
} // namespace mss
