// A deterministic order for summing the contributions of several ranks to the same matrix rows.
// PETSc adds the off-process entries of a matrix assembly in the order the messages arrive, so
// with three or more ranks a row that receives from two others sums them in an order that changes
// from run to run (round-off: |dx| ~ 1e-17 in a static solve, restarts not bitwise). Assembling in
// rounds fixes the order: in round 0 each rank adds the rows it owns; in round r >= 1 it adds the
// rows of the owners for which it is the r-th sender (senders of a receiver numbered in rank
// order), and a flush assembly ends the round, so that every receiver takes at most one message
// per round. The number of rounds is the largest number of ranks sending to one rank (its ghost
// neighbours), not the rank count.
#pragma once

#include "partition/distributed_lattice.hpp"

#include <vector>

namespace mss {

struct AssemblyRounds {
  std::vector<PetscInt> particle_round;     ///< per local particle: 0 owned, else the round of its owner
  PetscInt rounds = 0;                      ///< rounds after round 0, the same on every rank
  std::vector<std::vector<PetscInt>> cells; ///< per round: the local cells with a corner in it (round 0: all)
};

/// Collective.
PetscErrorCode ComputeAssemblyRounds(const DistributedLattice &lattice, AssemblyRounds &rounds);

} // namespace mss
