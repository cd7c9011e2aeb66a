// Helpers shared by the MPI tests: gather a particle vector in natural order on every rank.
#pragma once

#include "simulation/simulation.hpp"

#include <vector>

namespace mss {

/// All values of a particle vector (bs 3) in natural particle order, on every rank.
inline PetscErrorCode GatherNatural(const DistributedLattice &lattice, Vec particle_vector,
                                    std::vector<double> &values) {
  PetscFunctionBeginUser;
  Vec natural, gathered;
  VecScatter to_all;
  PetscCall(lattice.CreateNaturalVector(&natural));
  PetscCall(lattice.ToNatural(particle_vector, natural));
  PetscCall(VecScatterCreateToAll(natural, &to_all, &gathered));
  PetscCall(VecScatterBegin(to_all, natural, gathered, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecScatterEnd(to_all, natural, gathered, INSERT_VALUES, SCATTER_FORWARD));
  PetscInt size;
  const PetscScalar *array;
  PetscCall(VecGetSize(gathered, &size));
  PetscCall(VecGetArrayRead(gathered, &array));
  values.assign(array, array + size);
  PetscCall(VecRestoreArrayRead(gathered, &array));
  PetscCall(VecScatterDestroy(&to_all));
  PetscCall(VecDestroy(&gathered));
  PetscCall(VecDestroy(&natural));
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// Sets options from "name value" pairs (clearing them afterwards is the caller's job).
inline PetscErrorCode SetOptions(const std::vector<std::pair<std::string, std::string>> &options) {
  PetscFunctionBeginUser;
  for (const auto &option : options)
    PetscCall(PetscOptionsSetValue(nullptr, option.first.c_str(),
                                   option.second.empty() ? nullptr : option.second.c_str()));
  PetscFunctionReturn(PETSC_SUCCESS);
}

inline PetscErrorCode ClearOptions(const std::vector<std::pair<std::string, std::string>> &options) {
  PetscFunctionBeginUser;
  for (const auto &option : options)
    PetscCall(PetscOptionsClearValue(nullptr, option.first.c_str()));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
