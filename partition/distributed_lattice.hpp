// The lattice distributed over the ranks: each rank's cells (from the METIS block partition),
// the particles they use, which rank owns each particle, the ghost particles, and the PETSc
// objects that move data between them: a ghosted block vector (bs = 3) for positions and
// forces, and a scatter to the natural (partition-independent) particle order for output.
#pragma once

#include "lattice/lattice.hpp"
#include "partition/block_partition.hpp"

#include "common/petsc_compat.hpp"
#include <petscvec.h>

#include <array>
#include <unordered_map>
#include <vector>

namespace mss {

/// Summary of the partition quality.
struct PartitionQuality {
  PetscInt ranks = 1;
  GlobalId cells_max = 0;
  double cells_mean = 0;
  GlobalId ghosts_max = 0;
  double ghosts_mean = 0;
  GlobalId particles_owned_max = 0;
  int block_edge = 1;
  double partition_seconds = 0;
  double setup_seconds = 0;
};

/// The split-particle slots a rank keeps with spare slots: for its owned lattice points and
/// split particles at Setup, room for twice those split particles and at least 1/32 of the points.
PetscInt SpareCapacity(PetscInt lattice_points, PetscInt split_particles);

/// values[3 new + d] = values[3 parent + d] for each (new, parent) local slot pair of `copies`, all
/// parents read before any is written (a particle may be the parent of one and take another's
/// place: a removal renaming the particles at a split lattice point).
inline void CopyParentEntries(PetscScalar *values, const std::vector<std::array<PetscInt, 2>> &copies) {
  std::vector<PetscScalar> parents(3 * copies.size());
  for (size_t n = 0; n < copies.size(); ++n)
    for (int d = 0; d < 3; ++d)
      parents[3 * n + d] = values[3 * copies[n][1] + d];
  for (size_t n = 0; n < copies.size(); ++n)
    for (int d = 0; d < 3; ++d)
      values[3 * copies[n][0] + d] = parents[3 * n + d];
}

/// The same on a ghosted particle vector (block size 3), ghosts made current first (a parent may
/// be a ghost), and the entries of the `dropped` local slots set to 0.
PetscErrorCode CarryParticleEntries(Vec vector, const std::vector<std::array<PetscInt, 2>> &copies,
                                    const std::vector<PetscInt> &dropped);

class DistributedLattice {
public:
  DistributedLattice() = default;
  DistributedLattice(const DistributedLattice &) = delete;
  DistributedLattice &operator=(const DistributedLattice &) = delete;
  ~DistributedLattice();

  /// Partitions the lattice with METIS and builds ownership, ghosts and scatters. Collective.
  /// With `keep` (not empty, for this rank count), its partition of the cells is used instead.
  PetscErrorCode Setup(MPI_Comm comm, const Lattice &lattice, PetscInt max_blocks,
                       const BlockPartition *keep = nullptr);
  /// Before Setup: keep spare particle slots so that separations can be applied in place
  /// (ApplySeparation). Each rank's owned particles are then its lattice points, its split
  /// particles and free slots for more; its ghosts the lattice points its cells touch (all of
  /// them, also where a cell uses a split particle instead) and every slot of the split
  /// particles of the ranks whose blocks touch its own, used or not.
  void ReserveSpareSlots(bool reserve) { reserve_spare_slots_ = reserve; }
  bool HasSpareSlots() const { return reserve_spare_slots_; }

  /// What an in-place separation did on this rank: the local cells whose corners it may have
  /// changed (increasing), and for each new owned particle its slot and its parent's slot (the
  /// particle its owner cell held at that corner before; local, owned or ghost).
  struct SeparationUpdate {
    std::vector<PetscInt> cells;
    std::vector<std::array<PetscInt, 2>> copies; ///< (new owned slot, parent's local slot)
    std::vector<PetscInt> particles;             ///< local slots (owned, ghost) of every particle at a
                                                 ///< lattice point the separation touched
  };
  /// Whether `separation` (of the lattice, already applied to it) fits the spare slots of every
  /// rank. The same answer on every rank, without communication.
  bool SeparationFits(const Lattice::Separation &separation) const;
  /// Applies a separation in place: this lattice's copy separates the faces; where the new
  /// particles fit the spare slots of every rank (`applied`, the same on every rank), they take
  /// them (each in its owner's next slot, known to every rank that holds the owner's region), and
  /// the corners of the cells reached change. Vectors keep their layout; UpdateNaturalOrder must
  /// follow before outputs. Where they do not fit, only the copy of the lattice changed: the
  /// distributed lattice must be set up anew. Not collective.
  PetscErrorCode ApplySeparation(const std::vector<GlobalId> &faces, bool &applied,
                                 Lattice::Separation &separation, SeparationUpdate &update);
  /// What an in-place removal did on this rank: local cells by their index before the removal.
  struct RemovalUpdate {
    std::vector<PetscInt> removed;  ///< the local cells removed (increasing)
    std::vector<PetscInt> reached;  ///< the local cells left within one cell of a removed one (increasing)
    std::vector<PetscInt> cell_map; ///< each local cell's index after, -1 where removed
    std::vector<PetscInt>
        particles; ///< local slots of the particles some removed cell used and others still do
    std::vector<PetscInt> dropped; ///< local slots of the particles no cell uses any more
    std::vector<std::array<PetscInt, 2>>
        copies; ///< each particle made: its owned slot, its parent's local slot
  };
  /// Applies a removal in place (partition/removal_in_place.cpp): this lattice's copy removes the
  /// cells; where the particles it makes (a split lattice point's groups of cells changed) fit the
  /// spare slots of every rank (`applied`, the same on every rank), they take their slots, the
  /// corners of the cells reached change, the local cells' arrays close up over the removed cells
  /// and the particles no cell uses any more are dropped (their slots stay, as free slots:
  /// ParticleIds() negative, out of the natural order). Vectors keep their layout;
  /// UpdateNaturalOrder must follow before outputs. Where they do not fit, only the copy of the
  /// lattice changed: the distributed lattice must be set up anew. Not collective.
  PetscErrorCode ApplyRemoval(const std::vector<GlobalId> &cells, bool &applied, Lattice::Removal &removal,
                              RemovalUpdate &update);
  /// After ApplyRemoval: the cells per rank of Quality() counted anew. Collective.
  PetscErrorCode CountCells();
  /// Corner particles of the local cells at Setup as they would be without any separation (each
  /// lattice point's particle): the layout of the batches that separations then edit. Corners()
  /// where Setup found no separation (with spare slots) or without spare slots; not kept up to
  /// date by ApplySeparation (the batches are edited instead).
  const std::vector<PetscInt> &BaseCorners() const {
    return base_corners_.empty() ? cell_corners_ : base_corners_;
  }
  /// Whether local slot p holds a particle (spare slots may be free, particles dropped).
  bool SlotUsed(PetscInt p) const { return particle_ids_[p] >= 0; }
  /// A dropped lattice point's entry of ParticleIds() (negative, and sorted as the ids, so that
  /// the lattice points' runs stay sorted); the id from it.
  static GlobalId DroppedEntry(GlobalId id) { return -2 - id; }
  static GlobalId EntryId(GlobalId entry) { return entry >= 0 ? entry : -2 - entry; }
  /// The local slot of particle `id`, or -1 when it is not a particle of this rank.
  PetscInt LocalSlot(GlobalId id) const;
  /// Local index of the local cell `id`, or -1.
  PetscInt LocalCell(GlobalId id) const;
  /// After ApplySeparation, before the natural order's next use (outputs): builds it anew.
  /// Collective.
  PetscErrorCode UpdateNaturalOrder();
  /// The partition of the cells over the ranks.
  const BlockPartition &Partition() const { return partition_; }

  MPI_Comm Comm() const { return comm_; }
  const Lattice &GetLattice() const { return lattice_; }

  /// Local cells, sorted by natural cell id.
  PetscInt LocalCellCount() const { return (PetscInt)cell_ids_.size(); }
  const std::vector<GlobalId> &CellIds() const { return cell_ids_; }
  /// The 8 local particle indices of local cell c, at Corners()[8 c + a], a = i + 2 j + 4 k.
  const std::vector<PetscInt> &Corners() const { return cell_corners_; }

  /// Local particles: the owned ones first (sorted by natural id), then the ghosts (sorted).
  /// With spare slots: owned lattice points, owned split particles and free slots, then the
  /// ghost lattice points and the neighbours' split-particle slots; ParticleIds() is -1 at a free
  /// slot. Counts and the natural order are over particles, not slots.
  PetscInt OwnedCount() const { return owned_count_; }
  PetscInt GhostCount() const { return (PetscInt)particle_ids_.size() - owned_count_; }
  PetscInt LocalCount() const { return (PetscInt)particle_ids_.size(); }
  const std::vector<GlobalId> &ParticleIds() const { return particle_ids_; }
  GlobalId GlobalParticleCount() const { return global_particle_count_; }
  GlobalId GlobalCellCount() const { return lattice_.CellCount(); }
  /// PETSc block index of every local particle (owned, then ghosts), for ISLocalToGlobalMapping.
  std::vector<PetscInt> LocalToGlobalBlocks() const;
  /// PETSc (block) index of the first owned particle.
  PetscInt OwnedOffset() const { return owned_offset_; }

  /// A new ghosted vector with 3 components per particle (VecCreateGhostBlock). Caller destroys.
  PetscErrorCode CreateParticleVector(Vec *vector) const;
  /// A new vector in the natural particle order (bs = 3), for output. Caller destroys.
  PetscErrorCode CreateNaturalVector(Vec *vector) const;
  /// Copies a particle vector (bs 3) into the natural order.
  PetscErrorCode ToNatural(Vec particle_vector, Vec natural_vector) const;
  /// Copies a natural-order vector back into a particle vector (owned values only).
  PetscErrorCode FromNatural(Vec natural_vector, Vec particle_vector) const;
  /// Natural particle ids of this rank's part of the natural vector (increasing). When the local
  /// order already is the natural one on every rank (always at one rank), these are the owned
  /// particle ids, no copy is kept and ToNatural is a plain copy.
  struct IdRange {
    const GlobalId *begin_;
    size_t size_;
    size_t size() const { return size_; }
    const GlobalId *data() const { return begin_; }
    GlobalId operator[](size_t n) const { return begin_[n]; }
  };
  IdRange NaturalIds() const {
    EnsureNaturalOrder();
    return natural_is_local_ ? IdRange{particle_ids_.data(), (size_t)owned_count_}
                             : IdRange{natural_ids_.data(), natural_ids_.size()};
  }
  /// Global offset (in particles) of this rank's part of the natural vector.
  GlobalId NaturalOffset() const {
    EnsureNaturalOrder();
    return natural_offset_;
  }

  /// Builds the natural cell order (for frames; collective, once). The cell functions below need it.
  PetscErrorCode PrepareCellOutput() const;
  /// Cell vectors: one value (bs 1) or 8 values (bs 8) per local cell, in local cell order.
  PetscErrorCode CreateCellVector(PetscInt bs, Vec *vector) const;
  /// The same in the natural cell order (by natural cell id, increasing).
  PetscErrorCode CreateNaturalCellVector(PetscInt bs, Vec *vector) const;
  PetscErrorCode CellsToNatural(Vec cell_vector, Vec natural_vector) const;
  const std::vector<GlobalId> &NaturalCellIds() const { return natural_cell_ids_; }
  GlobalId NaturalCellOffset() const { return natural_cell_offset_; }
  /// Position of every local particle (owned and ghosts) in the natural particle order. Collective.
  PetscErrorCode NaturalParticleIndices(std::vector<GlobalId> &indices) const;

  /// Positions in the natural particle order of particles of this lattice, asked by any rank
  /// (each id must be a particle here). Collective.
  PetscErrorCode NaturalPositions(const std::vector<GlobalId> &ids, std::vector<PetscInt> &positions) const;

  const PartitionQuality &Quality() const { return quality_; }

private:
  PetscErrorCode BuildLocalCells(const BlockPartition &partition);
  PetscErrorCode BuildGhostIndices();
  PetscErrorCode BuildNaturalOrder() const;
  /// Stops with an internal error where the natural order is used stale.
  void EnsureNaturalOrder() const;
  /// Spare slots: this rank's split region and the neighbours' regions in its ghosts.
  PetscErrorCode BuildSpareRegions();
  /// The neighbour ranks: those with a block next to (or at) one of this rank's blocks.
  std::vector<int> NeighbourRanks() const;
  /// Places particle `id` (owned by `owner`) in the next slot of its owner's region; returns its
  /// local slot here, or -1 where this rank does not hold the region.
  PetscInt PlaceSplitParticle(GlobalId id, int owner);
  /// The rank owning split particle `id` (that of its owner cell).
  int SplitParticleOwner(GlobalId id) const;
  /// Whether the new split particles of `particles` (new id, parent) fit every rank's spare slots.
  bool ParticlesFit(const std::vector<std::array<GlobalId, 2>> &particles) const;
  /// The new particles take their slots (a split particle its owner's next slot, a lattice point
  /// its own); copies gets each new owned one's slot and its parent's local slot.
  PetscErrorCode PlaceParticles(const std::vector<std::array<GlobalId, 2>> &particles,
                                std::vector<std::array<PetscInt, 2>> &copies);
  /// The corners of the local cells `cells` set to the particles the lattice gives them now.
  PetscErrorCode UpdateCorners(const std::vector<PetscInt> &cells);

  MPI_Comm comm_ = MPI_COMM_NULL;
  PetscMPIInt rank_ = 0, size_ = 1;
  Lattice lattice_;
  std::vector<GlobalId> cell_ids_;
  std::vector<PetscInt> cell_corners_;
  std::vector<GlobalId> particle_ids_;
  std::vector<int> ghost_owner_;
  std::vector<PetscInt> ghost_blocks_;
  PetscInt owned_count_ = 0, owned_offset_ = 0;
  GlobalId global_particle_count_ = 0;
  mutable std::vector<GlobalId> natural_ids_;
  mutable GlobalId natural_offset_ = 0;
  mutable Vec natural_template_ = nullptr;
  mutable VecScatter to_natural_ = nullptr;
  mutable bool natural_is_local_ = false; ///< every rank's owned particles are its natural chunk, in order
  mutable bool natural_stale_ = false;    ///< a separation changed the particles since it was built
  // Spare slots (ReserveSpareSlots). Every rank's split region: its first owned slot after its
  // lattice points, its capacity and how many slots are used (known for every rank, kept up to
  // date by every rank from the separations it applies); where the neighbours' regions lie in
  // this rank's ghosts.
  bool reserve_spare_slots_ = false;
  std::vector<PetscInt> base_corners_;           ///< empty unless separations existed at Setup
  PetscInt owned_points_ = 0, ghost_points_ = 0; ///< owned and ghost lattice points (sorted runs)
  PetscInt owned_live_ = 0; ///< owned particles at Setup (sorted: the lattice points, then split)
  struct SplitRegion {
    PetscInt global_first = 0; ///< PETSc block index of its first slot
    PetscInt capacity = 0, used = 0;
    PetscInt local_first = -1; ///< here: the local slot of its first slot (owned or ghost), -1 if not held
  };
  std::vector<SplitRegion> regions_;                  ///< per rank
  std::unordered_map<GlobalId, PetscInt> split_slot_; ///< local slot of each split particle here
  mutable std::vector<GlobalId> natural_cell_ids_;    ///< built by PrepareCellOutput
  mutable GlobalId natural_cell_offset_ = 0;
  mutable VecScatter cell_to_natural_ = nullptr, cell_block_to_natural_ = nullptr;
  PartitionQuality quality_;
  BlockPartition partition_;
};

} // namespace mss
