// METIS k-way partition of the block graph of the lattice.
#include "partition/block_partition.hpp"

#include <metis.h>

#include <algorithm>

#define MetisCall(call)                                                                                      \
  do {                                                                                                       \
    int metis_status_ = (call);                                                                              \
    PetscCheck(metis_status_ == METIS_OK, PETSC_COMM_SELF, PETSC_ERR_LIB,                                    \
               "METIS failed with status %d in %s", metis_status_, #call);                                   \
  } while (0)

namespace mss {

static PetscErrorCode PartitionBlockGraph(const Lattice &lattice, int block_edge,
                                          const std::array<GlobalId, 3> &block_counts, int parts,
                                          std::vector<int> &block_rank) {
  PetscFunctionBeginUser;
  const GlobalId block_total = block_counts[0] * block_counts[1] * block_counts[2];
  block_rank.assign(block_total, 0);
  if (parts == 1) PetscFunctionReturn(PETSC_SUCCESS);
  const auto &cells = lattice.Cells();
  std::vector<idx_t> weight(block_total, 0);
  for (GlobalId k = 0; k < cells[2]; ++k)
    for (GlobalId j = 0; j < cells[1]; ++j)
      for (GlobalId i = 0; i < cells[0]; ++i)
        if (lattice.CellExists(i, j, k))
          ++weight[(i / block_edge) +
                   block_counts[0] * ((j / block_edge) + block_counts[1] * (k / block_edge))];
  std::vector<GlobalId> vertex_of_block(block_total, -1);
  std::vector<GlobalId> block_of_vertex;
  for (GlobalId b = 0; b < block_total; ++b)
    if (weight[b] > 0) vertex_of_block[b] = block_of_vertex.size(), block_of_vertex.push_back(b);
  const idx_t vertex_count = block_of_vertex.size();
  if (vertex_count <= parts) { // fewer blocks than ranks: one block each, some ranks idle
    for (idx_t v = 0; v < vertex_count; ++v)
      block_rank[block_of_vertex[v]] = v;
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  std::vector<idx_t> offsets(vertex_count + 1, 0), adjacency, vertex_weight(vertex_count);
  adjacency.reserve(6 * vertex_count);
  for (idx_t v = 0; v < vertex_count; ++v) {
    const GlobalId b = block_of_vertex[v];
    vertex_weight[v] = weight[b];
    const GlobalId bi = b % block_counts[0], bj = (b / block_counts[0]) % block_counts[1],
                   bk = b / (block_counts[0] * block_counts[1]);
    const GlobalId neighbours[6][3] = {{bi - 1, bj, bk}, {bi + 1, bj, bk}, {bi, bj - 1, bk},
                                       {bi, bj + 1, bk}, {bi, bj, bk - 1}, {bi, bj, bk + 1}};
    for (const auto &n : neighbours) {
      if (n[0] < 0 || n[1] < 0 || n[2] < 0 || n[0] >= block_counts[0] || n[1] >= block_counts[1] ||
          n[2] >= block_counts[2])
        continue;
      const GlobalId other = vertex_of_block[n[0] + block_counts[0] * (n[1] + block_counts[1] * n[2])];
      if (other >= 0) adjacency.push_back(other);
    }
    offsets[v + 1] = adjacency.size();
  }
  idx_t constraints = 1, part_count = parts, cut = 0;
  idx_t options[METIS_NOPTIONS];
  METIS_SetDefaultOptions(options);
  options[METIS_OPTION_SEED] = 1;
  options[METIS_OPTION_NUMBERING] = 0;
  // Load imbalance at most 0.1 % in cells (METIS's k-way default allows 3 %; the step time of an
  // explicit run is that of the most loaded rank).
  options[METIS_OPTION_UFACTOR] = 1;
  std::vector<idx_t> part(vertex_count, 0);
  idx_t vertices = vertex_count;
  MetisCall(METIS_PartGraphKway(&vertices, &constraints, offsets.data(), adjacency.data(),
                                vertex_weight.data(), nullptr, nullptr, &part_count, nullptr, nullptr,
                                options, &cut, part.data()));
  for (idx_t v = 0; v < vertex_count; ++v)
    block_rank[block_of_vertex[v]] = part[v];
  PetscFunctionReturn(PETSC_SUCCESS);
}

// The block edge and counts for a lattice: the smallest edge that keeps at most max_blocks blocks.
static void ChooseBlocks(const Lattice &lattice, PetscInt max_blocks, int &edge,
                         std::array<GlobalId, 3> &counts) {
  const auto &cells = lattice.Cells();
  edge = 1;
  auto count = [&](int e, int axis) { return (cells[axis] + e - 1) / e; };
  while (count(edge, 0) * count(edge, 1) * count(edge, 2) > max_blocks)
    ++edge;
  counts = {count(edge, 0), count(edge, 1), count(edge, 2)};
}

BlockPartition BlockPartition::FromBlockRanks(const Lattice &lattice, PetscInt max_blocks,
                                              const std::vector<int> &block_ranks) {
  BlockPartition partition;
  ChooseBlocks(lattice, max_blocks, partition.block_edge_, partition.block_counts_);
  if ((GlobalId)block_ranks.size() == partition.BlockCount()) partition.block_rank_ = block_ranks;
  return partition;
}

PetscErrorCode BlockPartition::Create(MPI_Comm comm, const Lattice &lattice, PetscInt max_blocks,
                                      BlockPartition &partition) {
  PetscMPIInt rank, size;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscCallMPI(MPI_Comm_size(comm, &size));
  const double start = MPI_Wtime();
  int edge;
  ChooseBlocks(lattice, max_blocks, edge, partition.block_counts_);
  partition.block_edge_ = edge;
  const GlobalId total = partition.BlockCount();
  if (rank == 0)
    PetscCall(PartitionBlockGraph(lattice, edge, partition.block_counts_, size, partition.block_rank_));
  else
    partition.block_rank_.assign(total, 0);
  PetscCallMPI(MPI_Bcast(partition.block_rank_.data(), (int)total, MPI_INT, 0, comm));
  partition.seconds_ = MPI_Wtime() - start;
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
