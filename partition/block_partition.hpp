// METIS partition of the lattice cells over ranks. Cells are grouped into cubic blocks of
// b^3 cells, with b chosen so that the block graph stays small (partitioning 10 million cells
// takes well under a second and never needs the whole fine cell graph); for small lattices b = 1
// and METIS sees the cell graph itself.
#pragma once

#include "lattice/lattice.hpp"

#include "common/petsc_compat.hpp"

#include <vector>

namespace mss {

class BlockPartition {
public:
  /// Partitions `lattice` into `parts` parts with METIS_PartGraphKway on the graph of non-empty
  /// blocks (vertex weight: existing cells of the block; edges between face neighbours). The
  /// result is deterministic (fixed METIS seed) and computed on rank 0, then broadcast.
  static PetscErrorCode Create(MPI_Comm comm, const Lattice &lattice, PetscInt max_blocks,
                               BlockPartition &partition);

  /// The partition whose block ranks are `block_ranks` (a saved partition, BlockRanks()), with the
  /// blocks `Create` would choose for this lattice; empty when the sizes do not match.
  static BlockPartition FromBlockRanks(const Lattice &lattice, PetscInt max_blocks,
                                       const std::vector<int> &block_ranks);
  const std::vector<int> &BlockRanks() const { return block_rank_; }
  bool Empty() const { return block_rank_.empty(); }

  /// Rank that owns cell (i, j, k).
  int CellRank(GlobalId i, GlobalId j, GlobalId k) const {
    return block_rank_[(i / block_edge_) +
                       block_counts_[0] * ((j / block_edge_) + block_counts_[1] * (k / block_edge_))];
  }
  /// The ranks of the row of blocks along x holding cells (., j, k): cell (i, j, k) is owned by
  /// BlockRanksAlongX(j, k)[i / BlockEdge()].
  const int *BlockRanksAlongX(GlobalId j, GlobalId k) const {
    return &block_rank_[block_counts_[0] * ((j / block_edge_) + block_counts_[1] * (k / block_edge_))];
  }
  int BlockEdge() const { return block_edge_; }
  const std::array<GlobalId, 3> &BlockCounts() const { return block_counts_; }
  GlobalId BlockCount() const { return block_counts_[0] * block_counts_[1] * block_counts_[2]; }
  double PartitionSeconds() const { return seconds_; }

private:
  int block_edge_ = 1;
  std::array<GlobalId, 3> block_counts_ = {0, 0, 0};
  std::vector<int> block_rank_; ///< rank of every block of the bounding box (empty blocks: 0)
  double seconds_ = 0;
};

} // namespace mss
