// Assembly rounds from the ghost particles' owners.
#include "partition/assembly_rounds.hpp"

#include <algorithm>
#include <map>
#include <numeric>

namespace mss {

PetscErrorCode ComputeAssemblyRounds(const DistributedLattice &lattice, AssemblyRounds &rounds) {
  MPI_Comm comm = lattice.Comm();
  PetscMPIInt size, rank;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  // the owner of every ghost particle, from the ranks' first owned particles
  std::vector<PetscInt> first(size);
  PetscInt offset = lattice.OwnedOffset();
  PetscCallMPI(MPI_Allgather(&offset, 1, MPIU_INT, first.data(), 1, MPIU_INT, comm));
  const std::vector<PetscInt> blocks = lattice.LocalToGlobalBlocks();
  std::vector<PetscMPIInt> owner(blocks.size(), rank);
  std::vector<PetscMPIInt> destinations;
  for (PetscInt p = lattice.OwnedCount(); p < lattice.LocalCount(); ++p) {
    owner[p] = (PetscMPIInt)(std::upper_bound(first.begin(), first.end(), blocks[p]) - first.begin() - 1);
    destinations.push_back(owner[p]);
  }
  std::sort(destinations.begin(), destinations.end());
  destinations.erase(std::unique(destinations.begin(), destinations.end()), destinations.end());
  // every rank's destinations, so that each can number the senders of its destinations
  PetscMPIInt count = (PetscMPIInt)destinations.size();
  std::vector<PetscMPIInt> counts(size), displacements(size + 1, 0);
  PetscCallMPI(MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, comm));
  for (int r = 0; r < size; ++r)
    displacements[r + 1] = displacements[r] + counts[r];
  std::vector<PetscMPIInt> all(displacements[size]);
  PetscCallMPI(MPI_Allgatherv(destinations.data(), count, MPI_INT, all.data(), counts.data(),
                              displacements.data(), MPI_INT, comm));
  std::vector<PetscInt> senders(size, 0); // per receiver, numbered in increasing sender rank
  std::map<PetscMPIInt, PetscInt> my_round;
  for (int sender = 0; sender < size; ++sender)
    for (int n = displacements[sender]; n < displacements[sender + 1]; ++n) {
      const PetscInt round = ++senders[all[n]];
      if (sender == rank) my_round[all[n]] = round;
    }
  rounds.rounds = size > 0 ? *std::max_element(senders.begin(), senders.end()) : 0;
  rounds.particle_round.assign(blocks.size(), 0);
  for (PetscInt p = lattice.OwnedCount(); p < lattice.LocalCount(); ++p)
    rounds.particle_round[p] = my_round[owner[p]];
  rounds.cells.assign(rounds.rounds + 1, {});
  const std::vector<PetscInt> &corners = lattice.Corners();
  rounds.cells[0].resize((size_t)lattice.LocalCellCount());
  std::iota(rounds.cells[0].begin(), rounds.cells[0].end(), 0);
  for (PetscInt c = 0; c < lattice.LocalCellCount(); ++c) {
    std::vector<PetscInt> cell_rounds;
    for (int a = 0; a < 8; ++a)
      cell_rounds.push_back(rounds.particle_round[corners[8 * c + a]]);
    std::sort(cell_rounds.begin(), cell_rounds.end());
    cell_rounds.erase(std::unique(cell_rounds.begin(), cell_rounds.end()), cell_rounds.end());
    for (PetscInt round : cell_rounds)
      if (round > 0) rounds.cells[round].push_back(c);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
