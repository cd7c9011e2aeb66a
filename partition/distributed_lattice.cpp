// Ownership, ghosts and natural ordering of the distributed lattice.
#include "partition/distributed_lattice.hpp"

#include <algorithm>
#include <limits>
#include <numeric>

namespace mss {

DistributedLattice::~DistributedLattice() {
  VecDestroy(&particle_template_);
  VecDestroy(&natural_template_);
  VecScatterDestroy(&to_natural_);
}

PetscErrorCode DistributedLattice::Setup(MPI_Comm comm, const Lattice &lattice, PetscInt max_blocks) {
  PetscFunctionBeginUser;
  const double start = MPI_Wtime();
  comm_ = comm;
  lattice_ = lattice;
  PetscCallMPI(MPI_Comm_rank(comm, &rank_));
  PetscCallMPI(MPI_Comm_size(comm, &size_));
  const auto &cells = lattice.Cells();
  PetscCheck((cells[0] + 1) * (cells[1] + 1) * (cells[2] + 1) * 3 < std::numeric_limits<PetscInt>::max(),
             comm, PETSC_ERR_SUP, "lattice_cells is too large for 32-bit PETSc indices: reduce nx*ny*nz");
  BlockPartition partition;
  PetscCall(BlockPartition::Create(comm, lattice, max_blocks, partition));
  PetscCall(BuildLocalCells(partition));
  PetscCall(BuildGhostIndices());
  PetscCall(VecCreateGhostBlock(comm, 3, 3 * owned_count_, PETSC_DECIDE, GhostCount(), ghost_blocks_.data(),
                                &particle_template_));
  PetscCall(BuildNaturalOrder());

  GlobalId local[3] = {(GlobalId)cell_ids_.size(), (GlobalId)GhostCount(), (GlobalId)owned_count_},
           maximum[3], sum[3];
  PetscCallMPI(MPI_Allreduce(local, maximum, 3, MPI_INT64_T, MPI_MAX, comm));
  PetscCallMPI(MPI_Allreduce(local, sum, 3, MPI_INT64_T, MPI_SUM, comm));
  quality_.ranks = size_;
  quality_.cells_max = maximum[0];
  quality_.cells_mean = double(sum[0]) / size_;
  quality_.ghosts_max = maximum[1];
  quality_.ghosts_mean = double(sum[1]) / size_;
  quality_.particles_owned_max = maximum[2];
  quality_.block_edge = partition.BlockEdge();
  quality_.partition_seconds = partition.PartitionSeconds();
  global_particle_count_ = sum[2];
  quality_.setup_seconds = MPI_Wtime() - start;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode DistributedLattice::BuildLocalCells(const BlockPartition &partition) {
  PetscFunctionBeginUser;
  const auto &cells = lattice_.Cells();
  GlobalId low[3] = {cells[0], cells[1], cells[2]}, high[3] = {-1, -1, -1};
  cell_ids_.clear();
  for (GlobalId k = 0; k < cells[2]; ++k)
    for (GlobalId j = 0; j < cells[1]; ++j)
      for (GlobalId i = 0; i < cells[0]; ++i)
        if (lattice_.CellExists(i, j, k) && partition.CellRank(i, j, k) == rank_) {
          cell_ids_.push_back(lattice_.CellId(i, j, k));
          const GlobalId index[3] = {i, j, k};
          for (int axis = 0; axis < 3; ++axis)
            low[axis] = std::min(low[axis], index[axis]), high[axis] = std::max(high[axis], index[axis]);
        }
  particle_ids_.clear();
  ghost_owner_.clear();
  cell_corners_.assign(8 * cell_ids_.size(), -1);
  owned_count_ = 0;
  if (cell_ids_.empty()) PetscFunctionReturn(PETSC_SUCCESS);
  // Dense map over the bounding box of this rank's particles: -2 unused, else local index.
  const GlobalId extent[3] = {high[0] - low[0] + 2, high[1] - low[1] + 2, high[2] - low[2] + 2};
  auto box_index = [&](GlobalId i, GlobalId j, GlobalId k) {
    return (i - low[0]) + extent[0] * ((j - low[1]) + extent[1] * (k - low[2]));
  };
  std::vector<PetscInt> local_index(extent[0] * extent[1] * extent[2], -2);
  for (GlobalId id : cell_ids_) {
    const auto c = lattice_.CellIndex(id);
    for (int a = 0; a < 8; ++a)
      local_index[box_index(c[0] + (a & 1), c[1] + ((a >> 1) & 1), c[2] + (a >> 2))] = -1;
  }
  std::vector<GlobalId> ghosts;
  std::vector<std::array<GlobalId, 3>> ghost_positions;
  for (GlobalId k = low[2]; k <= high[2] + 1; ++k)
    for (GlobalId j = low[1]; j <= high[1] + 1; ++j)
      for (GlobalId i = low[0]; i <= high[0] + 1; ++i) {
        PetscInt &entry = local_index[box_index(i, j, k)];
        if (entry == -2) continue;
        const auto owner_cell = lattice_.CellIndex(lattice_.LowestAdjacentCell(i, j, k));
        const int owner = partition.CellRank(owner_cell[0], owner_cell[1], owner_cell[2]);
        if (owner == rank_) {
          entry = owned_count_++;
          particle_ids_.push_back(lattice_.ParticleId(i, j, k));
        } else {
          ghosts.push_back(lattice_.ParticleId(i, j, k));
          ghost_owner_.push_back(owner);
          ghost_positions.push_back({i, j, k});
        }
      }
  for (size_t g = 0; g < ghosts.size(); ++g) {
    const auto &p = ghost_positions[g];
    local_index[box_index(p[0], p[1], p[2])] = owned_count_ + (PetscInt)g;
  }
  particle_ids_.insert(particle_ids_.end(), ghosts.begin(), ghosts.end());
  for (size_t c = 0; c < cell_ids_.size(); ++c) {
    const auto index = lattice_.CellIndex(cell_ids_[c]);
    for (int a = 0; a < 8; ++a)
      cell_corners_[8 * c + a] =
          local_index[box_index(index[0] + (a & 1), index[1] + ((a >> 1) & 1), index[2] + (a >> 2))];
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Sends `request[r]` to every rank r and returns in `answer[r]` what rank r sent back after
// applying `reply` to each received value. Collective.
template <typename Request, typename Answer, typename Reply>
static PetscErrorCode ExchangeRequests(MPI_Comm comm, MPI_Datatype request_type, MPI_Datatype answer_type,
                                       const std::vector<std::vector<Request>> &request,
                                       std::vector<std::vector<Answer>> &answer, Reply reply) {
  PetscMPIInt size;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  std::vector<int> send_count(size), receive_count(size), send_offset(size + 1, 0),
      receive_offset(size + 1, 0);
  for (int r = 0; r < size; ++r)
    send_count[r] = (int)request[r].size();
  PetscCallMPI(MPI_Alltoall(send_count.data(), 1, MPI_INT, receive_count.data(), 1, MPI_INT, comm));
  for (int r = 0; r < size; ++r) {
    send_offset[r + 1] = send_offset[r] + send_count[r];
    receive_offset[r + 1] = receive_offset[r] + receive_count[r];
  }
  std::vector<Request> send(send_offset[size]), received(receive_offset[size]);
  for (int r = 0; r < size; ++r)
    std::copy(request[r].begin(), request[r].end(), send.begin() + send_offset[r]);
  PetscCallMPI(MPI_Alltoallv(send.data(), send_count.data(), send_offset.data(), request_type,
                             received.data(), receive_count.data(), receive_offset.data(), request_type,
                             comm));
  std::vector<Answer> answers(received.size()), returned(send.size());
  PetscCall(reply(received, receive_offset, answers));
  PetscCallMPI(MPI_Alltoallv(answers.data(), receive_count.data(), receive_offset.data(), answer_type,
                             returned.data(), send_count.data(), send_offset.data(), answer_type, comm));
  answer.assign(size, {});
  for (int r = 0; r < size; ++r)
    answer[r].assign(returned.begin() + send_offset[r], returned.begin() + send_offset[r + 1]);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode DistributedLattice::BuildGhostIndices() {
  PetscFunctionBeginUser;
  PetscInt owned = owned_count_;
  owned_offset_ = 0;
  PetscCallMPI(MPI_Exscan(&owned, &owned_offset_, 1, MPIU_INT, MPI_SUM, comm_));
  if (rank_ == 0) owned_offset_ = 0;
  std::vector<std::vector<GlobalId>> request(size_);
  std::vector<std::vector<PetscInt>> slot(size_);
  for (PetscInt g = 0; g < GhostCount(); ++g) {
    request[ghost_owner_[g]].push_back(particle_ids_[owned_count_ + g]);
    slot[ghost_owner_[g]].push_back(g);
  }
  std::vector<std::vector<PetscInt>> answer;
  PetscCall(ExchangeRequests(
      comm_, MPI_INT64_T, MPIU_INT, request, answer,
      [&](const std::vector<GlobalId> &ids, const std::vector<int> &, std::vector<PetscInt> &indices) {
        PetscFunctionBeginUser;
        const auto owned_begin = particle_ids_.begin(), owned_end = particle_ids_.begin() + owned_count_;
        for (size_t n = 0; n < ids.size(); ++n) {
          const auto found = std::lower_bound(owned_begin, owned_end, ids[n]);
          PetscCheck(found != owned_end && *found == ids[n], PETSC_COMM_SELF, PETSC_ERR_PLIB,
                     "particle %" PetscInt64_FMT " requested as a ghost is not owned here",
                     (PetscInt64)ids[n]);
          indices[n] = owned_offset_ + (PetscInt)(found - owned_begin);
        }
        PetscFunctionReturn(PETSC_SUCCESS);
      }));
  ghost_blocks_.assign(GhostCount(), -1);
  for (int r = 0; r < size_; ++r)
    for (size_t n = 0; n < slot[r].size(); ++n)
      ghost_blocks_[slot[r][n]] = answer[r][n];
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode DistributedLattice::BuildNaturalOrder() {
  PetscFunctionBeginUser;
  // Natural order is by particle id, i.e. k-planes in order; give each rank a contiguous,
  // balanced range of planes.
  const GlobalId planes = lattice_.Cells()[2] + 1;
  std::vector<GlobalId> plane_count(planes, 0), plane_total(planes, 0);
  for (PetscInt p = 0; p < owned_count_; ++p)
    ++plane_count[lattice_.ParticleIndex(particle_ids_[p])[2]];
  PetscCallMPI(
      MPI_Allreduce(plane_count.data(), plane_total.data(), (int)planes, MPI_INT64_T, MPI_SUM, comm_));
  const GlobalId total = std::accumulate(plane_total.begin(), plane_total.end(), GlobalId(0));
  std::vector<int> plane_rank(planes);
  GlobalId before = 0;
  for (GlobalId p = 0; p < planes; ++p) {
    plane_rank[p] = (int)std::min<GlobalId>(size_ - 1, (before * size_) / std::max<GlobalId>(total, 1));
    before += plane_total[p];
  }
  std::vector<std::vector<GlobalId>> request(size_);
  for (PetscInt p = 0; p < owned_count_; ++p)
    request[plane_rank[lattice_.ParticleIndex(particle_ids_[p])[2]]].push_back(particle_ids_[p]);
  std::vector<std::vector<PetscInt>> answer;
  PetscCall(ExchangeRequests(
      comm_, MPI_INT64_T, MPIU_INT, request, answer,
      [&](const std::vector<GlobalId> &ids, const std::vector<int> &,
          std::vector<PetscInt> &indices) -> PetscErrorCode {
        PetscFunctionBeginUser;
        natural_ids_ = ids;
        std::sort(natural_ids_.begin(), natural_ids_.end());
        GlobalId count = natural_ids_.size();
        natural_offset_ = 0;
        PetscCallMPI(MPI_Exscan(&count, &natural_offset_, 1, MPI_INT64_T, MPI_SUM, comm_));
        if (rank_ == 0) natural_offset_ = 0;
        for (size_t n = 0; n < ids.size(); ++n)
          indices[n] = (PetscInt)(natural_offset_ +
                                  (std::lower_bound(natural_ids_.begin(), natural_ids_.end(), ids[n]) -
                                   natural_ids_.begin()));
        PetscFunctionReturn(PETSC_SUCCESS);
      }));
  std::vector<PetscInt> from, to;
  for (int r = 0; r < size_; ++r)
    for (size_t n = 0; n < request[r].size(); ++n) {
      const PetscInt local =
          (PetscInt)(std::lower_bound(particle_ids_.begin(), particle_ids_.begin() + owned_count_,
                                      request[r][n]) -
                     particle_ids_.begin());
      from.push_back(owned_offset_ + local);
      to.push_back(answer[r][n]);
    }
  PetscCall(VecCreateMPI(comm_, 3 * (PetscInt)natural_ids_.size(), PETSC_DETERMINE, &natural_template_));
  PetscCall(VecSetBlockSize(natural_template_, 3));
  IS from_set, to_set;
  PetscCall(ISCreateBlock(comm_, 3, (PetscInt)from.size(), from.data(), PETSC_COPY_VALUES, &from_set));
  PetscCall(ISCreateBlock(comm_, 3, (PetscInt)to.size(), to.data(), PETSC_COPY_VALUES, &to_set));
  PetscCall(VecScatterCreate(particle_template_, from_set, natural_template_, to_set, &to_natural_));
  PetscCall(ISDestroy(&from_set));
  PetscCall(ISDestroy(&to_set));
  PetscFunctionReturn(PETSC_SUCCESS);
}

std::vector<PetscInt> DistributedLattice::LocalToGlobalBlocks() const {
  std::vector<PetscInt> blocks(LocalCount());
  for (PetscInt p = 0; p < owned_count_; ++p)
    blocks[p] = owned_offset_ + p;
  std::copy(ghost_blocks_.begin(), ghost_blocks_.end(), blocks.begin() + owned_count_);
  return blocks;
}

PetscErrorCode DistributedLattice::CreateParticleVector(Vec *vector) const {
  PetscFunctionBeginUser;
  PetscCall(VecDuplicate(particle_template_, vector));
  PetscCall(VecSet(*vector, 0.0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode DistributedLattice::CreateNaturalVector(Vec *vector) const {
  PetscFunctionBeginUser;
  PetscCall(VecDuplicate(natural_template_, vector));
  PetscCall(VecSet(*vector, 0.0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode DistributedLattice::ToNatural(Vec particle_vector, Vec natural_vector) const {
  PetscFunctionBeginUser;
  PetscCall(VecScatterBegin(to_natural_, particle_vector, natural_vector, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecScatterEnd(to_natural_, particle_vector, natural_vector, INSERT_VALUES, SCATTER_FORWARD));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode DistributedLattice::FromNatural(Vec natural_vector, Vec particle_vector) const {
  PetscFunctionBeginUser;
  PetscCall(VecScatterBegin(to_natural_, natural_vector, particle_vector, INSERT_VALUES, SCATTER_REVERSE));
  PetscCall(VecScatterEnd(to_natural_, natural_vector, particle_vector, INSERT_VALUES, SCATTER_REVERSE));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
