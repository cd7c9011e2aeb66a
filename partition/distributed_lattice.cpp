// Ownership, ghosts and natural ordering of the distributed lattice.
#include "partition/distributed_lattice.hpp"

#include <algorithm>
#include <limits>
#include <numeric>
#include <queue>

namespace mss {

DistributedLattice::~DistributedLattice() {
  VecDestroy(&natural_template_);
  VecScatterDestroy(&to_natural_);
  VecScatterDestroy(&cell_to_natural_);
  VecScatterDestroy(&cell_block_to_natural_);
}

PetscErrorCode DistributedLattice::Setup(MPI_Comm comm, const Lattice &lattice, PetscInt max_blocks,
                                         const BlockPartition *keep) {
  PetscFunctionBeginUser;
  const double start = MPI_Wtime();
  comm_ = comm;
  lattice_ = lattice;
  PetscCallMPI(MPI_Comm_rank(comm, &rank_));
  PetscCallMPI(MPI_Comm_size(comm, &size_));
  const auto &cells = lattice.Cells();
  PetscCheck((cells[0] + 1) * (cells[1] + 1) * (cells[2] + 1) * 3 < std::numeric_limits<PetscInt>::max(),
             comm, PETSC_ERR_SUP, "lattice_cells is too large for 32-bit PETSc indices: reduce nx*ny*nz");
  if (keep && !keep->Empty())
    partition_ = BlockPartition::FromBlockRanks(lattice, max_blocks, keep->BlockRanks());
  if (partition_.Empty()) PetscCall(BlockPartition::Create(comm, lattice, max_blocks, partition_));
  const BlockPartition &partition = partition_;
  PetscCall(BuildLocalCells(partition));
  PetscCall(BuildGhostIndices());
  if (reserve_spare_slots_) PetscCall(BuildSpareRegions());
  natural_stale_ = false;
  PetscCall(BuildNaturalOrder());

  GlobalId local[3] = {(GlobalId)cell_ids_.size(), (GlobalId)GhostCount(), (GlobalId)owned_live_}, maximum[3],
           sum[3];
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
  const GlobalId edge = partition.BlockEdge();
  for (GlobalId k = 0; k < cells[2]; ++k)
    for (GlobalId j = 0; j < cells[1]; ++j) {
      const int *block_ranks = partition.BlockRanksAlongX(j, k);
      for (GlobalId block = 0; block * edge < cells[0]; ++block) {
        if (block_ranks[block] != rank_) continue; // another rank's block: none of its cells
        for (GlobalId i = block * edge; i < std::min((block + 1) * edge, cells[0]); ++i)
          if (lattice_.CellExists(i, j, k)) {
            cell_ids_.push_back(lattice_.CellId(i, j, k));
            const GlobalId index[3] = {i, j, k};
            for (int axis = 0; axis < 3; ++axis)
              low[axis] = std::min(low[axis], index[axis]), high[axis] = std::max(high[axis], index[axis]);
          }
      }
    }
  // the lattice index of each local cell in turn (increasing ids): the next along x without divisions
  std::array<GlobalId, 3> index = {0, 0, 0};
  GlobalId indexed = -2;
  auto cell_index = [&](GlobalId id) {
    if (id == indexed + 1 && index[0] + 1 < cells[0])
      ++index[0];
    else
      index = lattice_.CellIndex(id);
    indexed = id;
    return index;
  };
  particle_ids_.clear();
  ghost_owner_.clear();
  cell_corners_.assign(8 * cell_ids_.size(), -1);
  base_corners_.clear();
  split_slot_.clear();
  owned_count_ = owned_points_ = ghost_points_ = owned_live_ = 0;
  if (cell_ids_.empty()) PetscFunctionReturn(PETSC_SUCCESS);
  // Dense map over the bounding box of this rank's particles: -2 unused, else local index.
  const GlobalId extent[3] = {high[0] - low[0] + 2, high[1] - low[1] + 2, high[2] - low[2] + 2};
  auto box_index = [&](GlobalId i, GlobalId j, GlobalId k) {
    return (i - low[0]) + extent[0] * ((j - low[1]) + extent[1] * (k - low[2]));
  };
  std::vector<PetscInt> local_index(extent[0] * extent[1] * extent[2], -2);
  // particles split off lattice points (by a topology change): ids above every lattice point's
  std::vector<GlobalId> split;
  const GlobalId grid_points = lattice_.GridPointCount();
  // box_index of the corners of a cell, from its first corner's
  const GlobalId corner_offset[8] = {0,
                                     1,
                                     extent[0],
                                     extent[0] + 1,
                                     extent[0] * extent[1],
                                     extent[0] * extent[1] + 1,
                                     extent[0] * extent[1] + extent[0],
                                     extent[0] * extent[1] + extent[0] + 1};
  for (GlobalId id : cell_ids_) {
    const auto c = cell_index(id);
    const std::array<GlobalId, 8> particles = lattice_.CornerParticles(c[0], c[1], c[2]);
    const GlobalId first = box_index(c[0], c[1], c[2]);
    for (int a = 0; a < 8; ++a) {
      if (particles[a] >= grid_points) split.push_back(particles[a]);
      // with spare slots every lattice point of a local cell is a local particle (the layout of
      // the lattice before any separation, BaseCorners)
      if (particles[a] < grid_points || reserve_spare_slots_) local_index[first + corner_offset[a]] = -1;
    }
  }
  std::sort(split.begin(), split.end());
  split.erase(std::unique(split.begin(), split.end()), split.end());
  std::vector<GlobalId> ghosts;
  std::vector<std::array<GlobalId, 3>> ghost_positions;
  auto owner_rank = [&](GlobalId particle) {
    if (size_ == 1) return 0;
    const auto owner_cell = lattice_.CellIndex(lattice_.ParticleOwnerCell(particle));
    return partition.CellRank(owner_cell[0], owner_cell[1], owner_cell[2]);
  };
  for (GlobalId k = low[2]; k <= high[2] + 1; ++k)
    for (GlobalId j = low[1]; j <= high[1] + 1; ++j)
      for (GlobalId i = low[0]; i <= high[0] + 1; ++i) {
        PetscInt &entry = local_index[box_index(i, j, k)];
        if (entry == -2) continue;
        const int owner = owner_rank(lattice_.ParticleId(i, j, k));
        if (owner == rank_) {
          entry = owned_count_++;
          particle_ids_.push_back(lattice_.ParticleId(i, j, k));
        } else {
          ghosts.push_back(lattice_.ParticleId(i, j, k));
          ghost_owner_.push_back(owner);
          ghost_positions.push_back({i, j, k});
        }
      }
  const size_t grid_ghosts = ghosts.size();
  owned_points_ = owned_count_;
  ghost_points_ = (PetscInt)grid_ghosts;
  std::vector<PetscInt> split_index(split.size());
  for (size_t n = 0; n < split.size(); ++n) {
    const int owner = owner_rank(split[n]);
    if (owner == rank_) {
      split_index[n] = owned_count_++;
      particle_ids_.push_back(split[n]);
    } else {
      split_index[n] = -1 - (PetscInt)ghosts.size();
      ghosts.push_back(split[n]);
      ghost_owner_.push_back(owner);
    }
  }
  owned_live_ = owned_count_;
  if (reserve_spare_slots_) { // free slots after the owned split particles
    const PetscInt capacity = SpareCapacity(owned_points_, owned_count_ - owned_points_);
    particle_ids_.resize(owned_points_ + capacity, -1);
    owned_count_ = owned_points_ + capacity;
  }
  for (size_t g = 0; g < grid_ghosts; ++g) {
    const auto &p = ghost_positions[g];
    local_index[box_index(p[0], p[1], p[2])] = owned_count_ + (PetscInt)g;
  }
  for (PetscInt &index : split_index)
    if (index < 0) index = owned_count_ + (-1 - index);
  particle_ids_.insert(particle_ids_.end(), ghosts.begin(), ghosts.end());
  indexed = -2;
  const bool base_layout = reserve_spare_slots_ && !split.empty();
  base_corners_.assign(base_layout ? cell_corners_.size() : 0, -1);
  for (size_t c = 0; c < cell_ids_.size(); ++c) {
    const auto cell = cell_index(cell_ids_[c]);
    const std::array<GlobalId, 8> particles = lattice_.CornerParticles(cell[0], cell[1], cell[2]);
    const GlobalId first = box_index(cell[0], cell[1], cell[2]);
    for (int a = 0; a < 8; ++a) {
      cell_corners_[8 * c + a] =
          particles[a] >= grid_points
              ? split_index[std::lower_bound(split.begin(), split.end(), particles[a]) - split.begin()]
              : local_index[first + corner_offset[a]];
      if (base_layout) base_corners_[8 * c + a] = local_index[first + corner_offset[a]];
    }
  }
  for (size_t n = 0; n < split.size(); ++n)
    split_slot_[split[n]] = split_index[n];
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
        const auto owned_begin = particle_ids_.begin(), owned_end = particle_ids_.begin() + owned_live_;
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

// The ids of `runs` (one run per sender, runs[offsets[r]..offsets[r + 1]), each sorted, as every
// rank's ids are) merged into `merged`, increasing, and the place of each in it.
static void MergeRuns(const std::vector<GlobalId> &runs, const std::vector<int> &offsets,
                      std::vector<GlobalId> &merged, std::vector<size_t> &place) {
  const int count = (int)offsets.size() - 1;
  bool sorted = true;
  for (int r = 0; r < count && sorted; ++r)
    sorted = std::is_sorted(runs.begin() + offsets[r], runs.begin() + offsets[r + 1]);
  place.resize(runs.size());
  if (!sorted) { // not expected: sort them all
    merged = runs;
    std::sort(merged.begin(), merged.end());
    for (size_t n = 0; n < runs.size(); ++n)
      place[n] = std::lower_bound(merged.begin(), merged.end(), runs[n]) - merged.begin();
    return;
  }
  using Head = std::pair<GlobalId, int>; // the next id of a run, and the run
  std::priority_queue<Head, std::vector<Head>, std::greater<Head>> heads;
  std::vector<int> next(offsets.begin(), offsets.end() - 1);
  for (int r = 0; r < count; ++r)
    if (next[r] < offsets[r + 1]) heads.push({runs[next[r]], r});
  merged.clear();
  merged.reserve(runs.size());
  while (!heads.empty()) {
    const int r = heads.top().second;
    heads.pop();
    place[next[r]] = merged.size();
    merged.push_back(runs[next[r]]);
    if (++next[r] < offsets[r + 1]) heads.push({runs[next[r]], r});
  }
}

// The natural order of items (particles or cells) with sorted global ids on each rank: ranks
// take contiguous, balanced ranges of k-planes (natural ids grow plane by plane). Returns this
// rank's chunk of natural ids, its offset, and for every local item its natural position.
static PetscErrorCode BuildNaturalLayout(MPI_Comm comm, const std::vector<GlobalId> &ids,
                                         const std::vector<GlobalId> &plane_of_item, GlobalId planes,
                                         std::vector<GlobalId> &natural_ids, GlobalId &natural_offset,
                                         std::vector<PetscInt> &destination) {
  PetscMPIInt rank, size;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscCallMPI(MPI_Comm_size(comm, &size));
  std::vector<GlobalId> plane_count(planes, 0), plane_total(planes, 0);
  for (GlobalId plane : plane_of_item)
    ++plane_count[plane];
  PetscCallMPI(
      MPI_Allreduce(plane_count.data(), plane_total.data(), (int)planes, MPI_INT64_T, MPI_SUM, comm));
  const GlobalId total = std::accumulate(plane_total.begin(), plane_total.end(), GlobalId(0));
  std::vector<int> plane_rank(planes);
  GlobalId before = 0;
  for (GlobalId p = 0; p < planes; ++p) {
    plane_rank[p] = (int)std::min<GlobalId>(size - 1, (before * size) / std::max<GlobalId>(total, 1));
    before += plane_total[p];
  }
  std::vector<std::vector<GlobalId>> request(size);
  std::vector<std::vector<size_t>> slot(size);
  for (size_t n = 0; n < ids.size(); ++n) {
    request[plane_rank[plane_of_item[n]]].push_back(ids[n]);
    slot[plane_rank[plane_of_item[n]]].push_back(n);
  }
  std::vector<std::vector<PetscInt>> answer;
  PetscCall(ExchangeRequests(comm, MPI_INT64_T, MPIU_INT, request, answer,
                             [&](const std::vector<GlobalId> &received, const std::vector<int> &offsets,
                                 std::vector<PetscInt> &indices) -> PetscErrorCode {
                               PetscFunctionBeginUser;
                               std::vector<size_t> place;
                               MergeRuns(received, offsets, natural_ids, place);
                               GlobalId count = natural_ids.size();
                               natural_offset = 0;
                               PetscCallMPI(
                                   MPI_Exscan(&count, &natural_offset, 1, MPI_INT64_T, MPI_SUM, comm));
                               if (rank == 0) natural_offset = 0;
                               for (size_t n = 0; n < received.size(); ++n)
                                 indices[n] = (PetscInt)(natural_offset + (GlobalId)place[n]);
                               PetscFunctionReturn(PETSC_SUCCESS);
                             }));
  destination.assign(ids.size(), -1);
  for (int r = 0; r < size; ++r)
    for (size_t n = 0; n < slot[r].size(); ++n)
      destination[slot[r][n]] = answer[r][n];
  PetscFunctionReturn(PETSC_SUCCESS);
}

// A scatter from a vector laid out like `source` (block size bs, local items in order) to
// `target` (natural order), item n going to natural position destination[n].
static PetscErrorCode CreateNaturalScatter(MPI_Comm comm, Vec source, Vec target, PetscInt bs, PetscInt first,
                                           const std::vector<PetscInt> &destination, VecScatter *scatter) {
  PetscFunctionBeginUser;
  std::vector<PetscInt> from, to; // items without a destination (free slots) stay out
  for (size_t n = 0; n < destination.size(); ++n)
    if (destination[n] >= 0) from.push_back(first + (PetscInt)n), to.push_back(destination[n]);
  IS from_set, to_set;
  PetscCall(ISCreateBlock(comm, bs, (PetscInt)from.size(), from.data(), PETSC_COPY_VALUES, &from_set));
  PetscCall(ISCreateBlock(comm, bs, (PetscInt)to.size(), to.data(), PETSC_COPY_VALUES, &to_set));
  PetscCall(VecScatterCreate(source, from_set, target, to_set, scatter));
  PetscCall(ISDestroy(&from_set));
  PetscCall(ISDestroy(&to_set));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode DistributedLattice::BuildNaturalOrder() const {
  PetscFunctionBeginUser;
  natural_offset_ = 0;
  natural_ids_.clear();
  PetscCall(VecScatterDestroy(&to_natural_));
  PetscCall(VecDestroy(&natural_template_));
  // one rank: its owned particles, sorted by id, are the natural order (spare slots: not so)
  natural_is_local_ = size_ == 1 && !reserve_spare_slots_;
  if (natural_is_local_) PetscFunctionReturn(PETSC_SUCCESS);
  // the owned particles by id (with spare slots: the used slots, in any order)
  std::vector<std::pair<GlobalId, PetscInt>> owned;
  owned.reserve(owned_count_);
  for (PetscInt p = 0; p < owned_count_; ++p)
    if (particle_ids_[p] >= 0) owned.push_back({particle_ids_[p], p});
  if (!std::is_sorted(owned.begin(), owned.end())) std::sort(owned.begin(), owned.end());
  std::vector<GlobalId> ids(owned.size()), planes(owned.size());
  // particles split off lattice points have the largest ids: they come after the last plane
  const GlobalId point_planes = lattice_.Cells()[2] + 1,
                 plane_points = (lattice_.Cells()[0] + 1) * (lattice_.Cells()[1] + 1);
  for (size_t n = 0; n < owned.size(); ++n) {
    ids[n] = owned[n].first;
    planes[n] = ids[n] >= lattice_.GridPointCount() ? point_planes : ids[n] / plane_points;
  }
  std::vector<PetscInt> sorted_destination, destination(owned_count_, -1);
  PetscCall(BuildNaturalLayout(comm_, ids, planes, point_planes + 1, natural_ids_, natural_offset_,
                               sorted_destination));
  for (size_t n = 0; n < owned.size(); ++n)
    destination[owned[n].second] = sorted_destination[n];
  // Without repartitioning the natural order is the local one (one rank, or ranks owning
  // consecutive ranges of particle ids): then no scatter and no copy of the ids are kept.
  PetscBool identity = (PetscBool)(natural_ids_.size() == (size_t)owned_count_);
  for (PetscInt p = 0; identity && p < owned_count_; ++p)
    identity = (PetscBool)(destination[p] == natural_offset_ + p);
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &identity, 1, MPIU_BOOL, MPI_LAND, comm_));
  natural_is_local_ = identity;
  if (natural_is_local_) {
    std::vector<GlobalId>().swap(natural_ids_);
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  Vec particles;
  PetscCall(CreateParticleVector(&particles));
  PetscCall(VecCreateMPI(comm_, 3 * (PetscInt)natural_ids_.size(), PETSC_DETERMINE, &natural_template_));
  PetscCall(VecSetBlockSize(natural_template_, 3));
  PetscCall(
      CreateNaturalScatter(comm_, particles, natural_template_, 3, owned_offset_, destination, &to_natural_));
  PetscCall(VecDestroy(&particles));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode DistributedLattice::PrepareCellOutput() const {
  PetscFunctionBeginUser;
  if (cell_to_natural_) PetscFunctionReturn(PETSC_SUCCESS);
  std::vector<GlobalId> planes(cell_ids_.size());
  std::vector<PetscInt> destination;
  for (size_t c = 0; c < cell_ids_.size(); ++c)
    planes[c] = lattice_.CellIndex(cell_ids_[c])[2];
  PetscCall(BuildNaturalLayout(comm_, cell_ids_, planes, lattice_.Cells()[2], natural_cell_ids_,
                               natural_cell_offset_, destination));
  PetscInt cell_count = (PetscInt)cell_ids_.size(), cell_offset = 0;
  PetscCallMPI(MPI_Exscan(&cell_count, &cell_offset, 1, MPIU_INT, MPI_SUM, comm_));
  if (rank_ == 0) cell_offset = 0;
  for (int bs : {1, 8}) {
    Vec cells, natural_cells;
    PetscCall(VecCreateMPI(comm_, bs * cell_count, PETSC_DETERMINE, &cells));
    PetscCall(VecCreateMPI(comm_, bs * (PetscInt)natural_cell_ids_.size(), PETSC_DETERMINE, &natural_cells));
    PetscCall(VecSetBlockSize(cells, bs));
    PetscCall(VecSetBlockSize(natural_cells, bs));
    VecScatter &scatter = bs == 1 ? cell_to_natural_ : cell_block_to_natural_;
    PetscCall(CreateNaturalScatter(comm_, cells, natural_cells, bs, cell_offset, destination, &scatter));
    PetscCall(VecDestroy(&cells));
    PetscCall(VecDestroy(&natural_cells));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode DistributedLattice::CreateCellVector(PetscInt bs, Vec *vector) const {
  PetscFunctionBeginUser;
  PetscCall(VecCreateMPI(comm_, bs * LocalCellCount(), PETSC_DETERMINE, vector));
  PetscCall(VecSetBlockSize(*vector, bs));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode DistributedLattice::CreateNaturalCellVector(PetscInt bs, Vec *vector) const {
  PetscFunctionBeginUser;
  PetscCall(VecCreateMPI(comm_, bs * (PetscInt)natural_cell_ids_.size(), PETSC_DETERMINE, vector));
  PetscCall(VecSetBlockSize(*vector, bs));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode DistributedLattice::CellsToNatural(Vec cell_vector, Vec natural_vector) const {
  PetscInt bs;
  PetscFunctionBeginUser;
  PetscCall(VecGetBlockSize(cell_vector, &bs));
  PetscCheck(bs == 1 || bs == 8, comm_, PETSC_ERR_ARG_WRONG, "cell vectors have block size 1 or 8");
  VecScatter scatter = bs == 1 ? cell_to_natural_ : cell_block_to_natural_;
  PetscCall(VecScatterBegin(scatter, cell_vector, natural_vector, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecScatterEnd(scatter, cell_vector, natural_vector, INSERT_VALUES, SCATTER_FORWARD));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode DistributedLattice::NaturalParticleIndices(std::vector<GlobalId> &indices) const {
  PetscFunctionBeginUser;
  Vec natural, particles;
  PetscCall(CreateNaturalVector(&natural));
  PetscCall(CreateParticleVector(&particles));
  PetscScalar *values;
  PetscCall(VecGetArray(natural, &values));
  for (size_t n = 0; n < NaturalIds().size(); ++n)
    for (int d = 0; d < 3; ++d)
      values[3 * n + d] = (PetscScalar)(natural_offset_ + (GlobalId)n);
  PetscCall(VecRestoreArray(natural, &values));
  PetscCall(FromNatural(natural, particles));
  PetscCall(VecGhostUpdateBegin(particles, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecGhostUpdateEnd(particles, INSERT_VALUES, SCATTER_FORWARD));
  Vec local;
  const PetscScalar *read;
  PetscCall(VecGhostGetLocalForm(particles, &local));
  PetscCall(VecGetArrayRead(local, &read));
  indices.resize(LocalCount());
  for (PetscInt p = 0; p < LocalCount(); ++p)
    indices[p] = (GlobalId)read[3 * p];
  PetscCall(VecRestoreArrayRead(local, &read));
  PetscCall(VecGhostRestoreLocalForm(particles, &local));
  PetscCall(VecDestroy(&natural));
  PetscCall(VecDestroy(&particles));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode DistributedLattice::NaturalPositions(const std::vector<GlobalId> &ids,
                                                    std::vector<PetscInt> &positions) const {
  PetscFunctionBeginUser;
  // each rank's natural chunk is a range of increasing ids, the chunks in rank order
  const IdRange chunk = NaturalIds();
  const GlobalId first = chunk.size() ? chunk[0] : std::numeric_limits<GlobalId>::max();
  std::vector<GlobalId> firsts(size_);
  PetscCallMPI(MPI_Allgather(&first, 1, MPI_INT64_T, firsts.data(), 1, MPI_INT64_T, comm_));
  std::vector<std::vector<GlobalId>> request(size_);
  std::vector<std::vector<size_t>> slot(size_);
  for (size_t n = 0; n < ids.size(); ++n) {
    int holder = 0; // the last rank whose chunk starts at or below the id
    for (int r = 0; r < size_; ++r)
      if (firsts[r] <= ids[n]) holder = r;
    request[holder].push_back(ids[n]);
    slot[holder].push_back(n);
  }
  std::vector<std::vector<PetscInt>> answer;
  PetscCall(ExchangeRequests(
      comm_, MPI_INT64_T, MPIU_INT, request, answer,
      [&](const std::vector<GlobalId> &asked, const std::vector<int> &, std::vector<PetscInt> &found) {
        PetscFunctionBeginUser;
        const GlobalId *begin = chunk.data(), *end = chunk.data() + chunk.size();
        for (size_t n = 0; n < asked.size(); ++n) {
          const GlobalId *at = std::lower_bound(begin, end, asked[n]);
          PetscCheck(at != end && *at == asked[n], PETSC_COMM_SELF, PETSC_ERR_PLIB,
                     "particle %" PetscInt64_FMT " is not a particle of the lattice", (PetscInt64)asked[n]);
          found[n] = (PetscInt)(natural_offset_ + (at - begin));
        }
        PetscFunctionReturn(PETSC_SUCCESS);
      }));
  positions.assign(ids.size(), -1);
  for (int r = 0; r < size_; ++r)
    for (size_t n = 0; n < slot[r].size(); ++n)
      positions[slot[r][n]] = answer[r][n];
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
  PetscCall(VecCreateGhostBlock(comm_, 3, 3 * owned_count_, PETSC_DECIDE, GhostCount(), ghost_blocks_.data(),
                                vector));
  PetscCall(VecSet(*vector, 0.0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode DistributedLattice::CreateNaturalVector(Vec *vector) const {
  PetscFunctionBeginUser;
  PetscCall(VecCreateMPI(comm_, 3 * (PetscInt)NaturalIds().size(), PETSC_DETERMINE, vector));
  PetscCall(VecSetBlockSize(*vector, 3));
  PetscCall(VecSet(*vector, 0.0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode DistributedLattice::ToNatural(Vec particle_vector, Vec natural_vector) const {
  PetscFunctionBeginUser;
  if (natural_is_local_) {
    PetscCall(VecCopy(particle_vector, natural_vector));
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  PetscCall(VecScatterBegin(to_natural_, particle_vector, natural_vector, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecScatterEnd(to_natural_, particle_vector, natural_vector, INSERT_VALUES, SCATTER_FORWARD));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode DistributedLattice::FromNatural(Vec natural_vector, Vec particle_vector) const {
  PetscFunctionBeginUser;
  if (natural_is_local_) {
    PetscCall(VecCopy(natural_vector, particle_vector));
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  PetscCall(VecScatterBegin(to_natural_, natural_vector, particle_vector, INSERT_VALUES, SCATTER_REVERSE));
  PetscCall(VecScatterEnd(to_natural_, natural_vector, particle_vector, INSERT_VALUES, SCATTER_REVERSE));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
