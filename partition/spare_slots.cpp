// Separations applied in place: the spare particle slots of the distributed lattice, where the
// particles a separation makes go without changing the layout of any vector.
#include "partition/distributed_lattice.hpp"

#include <algorithm>

namespace mss {

PetscErrorCode CarryParticleEntries(Vec vector, const std::vector<std::array<PetscInt, 2>> &copies,
                                    const std::vector<PetscInt> &dropped) {
  Vec local;
  PetscScalar *v;
  PetscFunctionBeginUser;
  PetscCall(VecGhostUpdateBegin(vector, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecGhostUpdateEnd(vector, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecGhostGetLocalForm(vector, &local));
  PetscCall(VecGetArray(local, &v));
  CopyParentEntries(v, copies);
  for (PetscInt p : dropped)
    for (int d = 0; d < 3; ++d)
      v[3 * p + d] = 0;
  PetscCall(VecRestoreArray(local, &v));
  PetscCall(VecGhostRestoreLocalForm(vector, &local));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscInt SpareCapacity(PetscInt lattice_points, PetscInt split_particles) {
  return std::max<PetscInt>({64, lattice_points / 32, 2 * split_particles});
}

std::vector<int> DistributedLattice::NeighbourRanks() const {
  const std::array<GlobalId, 3> &n = partition_.BlockCounts();
  const std::vector<int> &ranks = partition_.BlockRanks();
  std::vector<char> neighbour(size_, 0);
  for (GlobalId k = 0; k < n[2]; ++k)
    for (GlobalId j = 0; j < n[1]; ++j)
      for (GlobalId i = 0; i < n[0]; ++i) {
        if (ranks[i + n[0] * (j + n[1] * k)] != rank_) continue;
        for (GlobalId dk = std::max<GlobalId>(k - 1, 0); dk <= std::min(k + 1, n[2] - 1); ++dk)
          for (GlobalId dj = std::max<GlobalId>(j - 1, 0); dj <= std::min(j + 1, n[1] - 1); ++dj)
            for (GlobalId di = std::max<GlobalId>(i - 1, 0); di <= std::min(i + 1, n[0] - 1); ++di)
              neighbour[ranks[di + n[0] * (dj + n[1] * dk)]] = 1;
      }
  std::vector<int> list;
  for (int r = 0; r < size_; ++r)
    if (neighbour[r] && r != rank_) list.push_back(r);
  return list;
}

// The ghosts were the lattice points, then the split particles other ranks own (BuildLocalCells);
// the split particles move to their place in their owner's region, which this rank holds whole.
PetscErrorCode DistributedLattice::BuildSpareRegions() {
  PetscFunctionBeginUser;
  const PetscInt mine[3] = {owned_offset_ + owned_points_, owned_count_ - owned_points_,
                            owned_live_ - owned_points_};
  std::vector<PetscInt> all(3 * (size_t)size_);
  PetscCallMPI(MPI_Allgather(mine, 3, MPIU_INT, all.data(), 3, MPIU_INT, comm_));
  regions_.assign(size_, SplitRegion{});
  for (int r = 0; r < size_; ++r)
    regions_[r] = {all[3 * r], all[3 * r + 1], all[3 * r + 2], -1};
  regions_[rank_].local_first = owned_points_;
  // the new ghost layout: the lattice points, then each neighbour's region in rank order
  const PetscInt ghost_first = owned_count_, split_ghosts = GhostCount() - ghost_points_;
  std::vector<GlobalId> ids(particle_ids_.begin(), particle_ids_.begin() + ghost_first + ghost_points_);
  std::vector<int> owners(ghost_owner_.begin(), ghost_owner_.begin() + ghost_points_);
  std::vector<PetscInt> blocks(ghost_blocks_.begin(), ghost_blocks_.begin() + ghost_points_);
  for (int r : NeighbourRanks()) {
    regions_[r].local_first = (PetscInt)ids.size();
    for (PetscInt s = 0; s < regions_[r].capacity; ++s) {
      ids.push_back(-1);
      owners.push_back(r);
      blocks.push_back(regions_[r].global_first + s);
    }
  }
  std::vector<PetscInt> moved(split_ghosts); // new slot of each split ghost
  for (PetscInt g = 0; g < split_ghosts; ++g) {
    const PetscInt old = ghost_points_ + g;
    const SplitRegion &region = regions_[ghost_owner_[old]];
    const GlobalId id = particle_ids_[ghost_first + old];
    PetscCheck(region.local_first >= 0, PETSC_COMM_SELF, PETSC_ERR_PLIB,
               "split particle %" PetscInt64_FMT " of rank %d: not a neighbour", (PetscInt64)id,
               ghost_owner_[old]);
    moved[g] = region.local_first + (ghost_blocks_[old] - region.global_first);
    ids[moved[g]] = id;
    split_slot_[id] = moved[g];
  }
  const PetscInt first_split_ghost = ghost_first + ghost_points_;
  for (PetscInt &corner : cell_corners_)
    if (corner >= first_split_ghost) corner = moved[corner - first_split_ghost];
  particle_ids_.swap(ids);
  ghost_owner_.swap(owners);
  ghost_blocks_.swap(blocks);
  PetscFunctionReturn(PETSC_SUCCESS);
}

int DistributedLattice::SplitParticleOwner(GlobalId id) const {
  if (size_ == 1) return 0;
  const std::array<GlobalId, 3> cell = lattice_.CellIndex(lattice_.ParticleOwnerCell(id));
  return partition_.CellRank(cell[0], cell[1], cell[2]);
}

bool DistributedLattice::SeparationFits(const Lattice::Separation &separation) const {
  return reserve_spare_slots_ && ParticlesFit(separation.particles);
}

bool DistributedLattice::ParticlesFit(const std::vector<std::array<GlobalId, 2>> &particles) const {
  std::vector<PetscInt> added(size_, 0);
  for (const auto &particle : particles)
    if (particle[0] >= lattice_.GridPointCount()) ++added[SplitParticleOwner(particle[0])];
  for (int r = 0; r < size_; ++r)
    if (regions_[r].used + added[r] > regions_[r].capacity) return false;
  return true;
}

PetscErrorCode DistributedLattice::PlaceParticles(const std::vector<std::array<GlobalId, 2>> &particles,
                                                  std::vector<std::array<PetscInt, 2>> &copies) {
  PetscFunctionBeginUser;
  for (const auto &particle : particles) {
    PetscInt slot;
    bool owned;
    if (particle[0] < lattice_.GridPointCount()) { // a lattice point's slot, kept since the set-up
      slot = LocalSlot(particle[0]);
      owned = slot >= 0 && slot < owned_count_;
    } else {
      const int owner = SplitParticleOwner(particle[0]);
      slot = PlaceSplitParticle(particle[0], owner);
      owned = owner == rank_;
    }
    if (!owned) continue;
    const PetscInt parent = LocalSlot(particle[1]);
    PetscCheck(parent >= 0, PETSC_COMM_SELF, PETSC_ERR_PLIB,
               "the parent of particle %" PetscInt64_FMT " is not a particle of this rank",
               (PetscInt64)particle[0]);
    copies.push_back({slot, parent});
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode DistributedLattice::UpdateCorners(const std::vector<PetscInt> &cells) {
  PetscFunctionBeginUser;
  for (PetscInt c : cells) {
    const std::array<GlobalId, 3> index = lattice_.CellIndex(cell_ids_[c]);
    const std::array<GlobalId, 8> particles = lattice_.CornerParticles(index[0], index[1], index[2]);
    for (int a = 0; a < 8; ++a) {
      PetscInt &corner = cell_corners_[8 * c + a];
      if (particle_ids_[corner] == particles[a]) continue;
      corner = LocalSlot(particles[a]);
      PetscCheck(corner >= 0, PETSC_COMM_SELF, PETSC_ERR_PLIB,
                 "particle %" PetscInt64_FMT " of a local cell is not a particle of this rank",
                 (PetscInt64)particles[a]);
    }
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscInt DistributedLattice::PlaceSplitParticle(GlobalId id, int owner) {
  SplitRegion &region = regions_[owner];
  const PetscInt index = region.used++;
  if (region.local_first < 0) return -1;
  const PetscInt slot = region.local_first + index;
  particle_ids_[slot] = id;
  split_slot_[id] = slot;
  return slot;
}

PetscInt DistributedLattice::LocalSlot(GlobalId id) const {
  if (id >= lattice_.GridPointCount()) {
    const auto found = split_slot_.find(id);
    return found == split_slot_.end() ? -1 : found->second;
  }
  // the lattice points' runs are sorted by id (a dropped one's entry keeps its place)
  const auto owned = particle_ids_.begin(), ghosts = particle_ids_.begin() + owned_count_;
  auto below = [](GlobalId entry, GlobalId id) { return EntryId(entry) < id; };
  auto at = std::lower_bound(owned, owned + owned_points_, id, below);
  if (at != owned + owned_points_ && *at == id) return (PetscInt)(at - owned);
  at = std::lower_bound(ghosts, ghosts + ghost_points_, id, below);
  if (at != ghosts + ghost_points_ && *at == id) return (PetscInt)(at - owned);
  return -1;
}

PetscInt DistributedLattice::LocalCell(GlobalId id) const {
  const auto at = std::lower_bound(cell_ids_.begin(), cell_ids_.end(), id);
  return at != cell_ids_.end() && *at == id ? (PetscInt)(at - cell_ids_.begin()) : -1;
}

PetscErrorCode DistributedLattice::ApplySeparation(const std::vector<GlobalId> &faces, bool &applied,
                                                   Lattice::Separation &separation,
                                                   SeparationUpdate &update) {
  PetscFunctionBeginUser;
  separation = lattice_.SeparateFacesReporting(faces);
  update = SeparationUpdate{};
  applied = SeparationFits(separation);
  if (!applied) PetscFunctionReturn(PETSC_SUCCESS);
  PetscCall(PlaceParticles(separation.particles, update.copies));
  for (const auto &particle : separation.particles)
    for (GlobalId id : {particle[0], particle[1]}) {
      const PetscInt slot = LocalSlot(id);
      if (slot >= 0) update.particles.push_back(slot);
    }
  std::sort(update.particles.begin(), update.particles.end());
  update.particles.erase(std::unique(update.particles.begin(), update.particles.end()),
                         update.particles.end());
  for (GlobalId id : separation.cells)
    if (const PetscInt c = LocalCell(id); c >= 0) update.cells.push_back(c);
  PetscCall(UpdateCorners(update.cells));
  global_particle_count_ += (GlobalId)separation.particles.size();
  natural_stale_ = true;
  PetscFunctionReturn(PETSC_SUCCESS);
}

void DistributedLattice::EnsureNaturalOrder() const {
  if (natural_stale_)
    PetscCallAbort(comm_,
                   PetscError(comm_, __LINE__, PETSC_FUNCTION_NAME, __FILE__, PETSC_ERR_PLIB,
                              PETSC_ERROR_INITIAL, "the natural order is used before UpdateNaturalOrder"));
}

PetscErrorCode DistributedLattice::UpdateNaturalOrder() {
  PetscFunctionBeginUser;
  if (!natural_stale_) PetscFunctionReturn(PETSC_SUCCESS);
  natural_stale_ = false;
  PetscCall(BuildNaturalOrder());
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
