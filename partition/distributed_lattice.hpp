// The lattice distributed over the ranks: each rank's cells (from the METIS block partition),
// the particles they use, which rank owns each particle, the ghost particles, and the PETSc
// objects that move data between them: a ghosted block vector (bs = 3) for positions and
// forces, and a scatter to the natural (partition-independent) particle order for output.
#pragma once

#include "lattice/lattice.hpp"
#include "partition/block_partition.hpp"

#include "common/petsc_compat.hpp"
#include <petscvec.h>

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
    return natural_is_local_ ? IdRange{particle_ids_.data(), (size_t)owned_count_}
                             : IdRange{natural_ids_.data(), natural_ids_.size()};
  }
  /// Global offset (in particles) of this rank's part of the natural vector.
  GlobalId NaturalOffset() const { return natural_offset_; }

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
  PetscErrorCode BuildNaturalOrder();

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
  std::vector<GlobalId> natural_ids_;
  GlobalId natural_offset_ = 0;
  Vec particle_template_ = nullptr, natural_template_ = nullptr;
  VecScatter to_natural_ = nullptr;
  bool natural_is_local_ = false; ///< every rank's owned particles are its natural chunk, in order
  mutable std::vector<GlobalId> natural_cell_ids_; ///< built by PrepareCellOutput
  mutable GlobalId natural_cell_offset_ = 0;
  mutable VecScatter cell_to_natural_ = nullptr, cell_block_to_natural_ = nullptr;
  PartitionQuality quality_;
  BlockPartition partition_;
};

} // namespace mss
