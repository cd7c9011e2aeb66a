// Topology changes of a simulation: the removal regions checked and the checkpoint's changes
// applied at set-up, and a change between steps applied by rebuilding the distributed system and
// moving the state to it through the natural particle order.
#include "simulation/simulation.hpp"

#include "model/tool_geometry.hpp"

#include <algorithm>

namespace mss {

namespace {

bool InRemovalRegion(const Scene::Removal &removal, const Eigen::Vector3d &point) {
  return DistanceToTool(removal.region, removal.center, point).gap <= 0;
}

/// An input error when no cell centre of the rest configuration lies in a removal region, or when
/// the regions together hold every cell.
PetscErrorCode CheckRemovalRegions(MPI_Comm comm, const Scene &scene, const Lattice &lattice) {
  PetscFunctionBeginUser;
  if (scene.removals.empty()) PetscFunctionReturn(PETSC_SUCCESS);
  const std::array<GlobalId, 3> &n = lattice.Cells();
  const double h = lattice.Spacing();
  std::vector<GlobalId> inside(scene.removals.size(), 0);
  GlobalId removed = 0;
  for (GlobalId k = 0; k < n[2]; ++k)
    for (GlobalId j = 0; j < n[1]; ++j)
      for (GlobalId i = 0; i < n[0]; ++i) {
        if (!lattice.CellExists(i, j, k)) continue;
        const Eigen::Vector3d centre((i + 0.5) * h, (j + 0.5) * h, (k + 0.5) * h);
        bool any = false;
        for (size_t r = 0; r < scene.removals.size(); ++r)
          if (InRemovalRegion(scene.removals[r], centre)) ++inside[r], any = true;
        removed += any;
      }
  for (size_t r = 0; r < scene.removals.size(); ++r) {
    const char *name = scene.removals[r].name.c_str();
    PetscCheck(inside[r] > 0, comm, PETSC_ERR_USER_INPUT,
               "remove_%s: the region holds no cell centre of the body (at rest): move remove_%s_position "
               "or enlarge the region",
               name, name);
  }
  PetscCheck(
      removed < lattice.CellCount(), comm, PETSC_ERR_USER_INPUT,
      "the removal regions hold every cell of the body (at rest): make the remove_NAME regions smaller");
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// Whether `changed` (the lattice after a change) leaves the most loaded rank of `distributed`'s
/// partition with more than (1 + rebalance_tolerance) times the mean of the cells: each rank
/// counts its cells still there. Collective.
PetscErrorCode Unbalanced(const DistributedLattice &distributed, const Lattice &changed, bool &unbalanced) {
  PetscFunctionBeginUser;
  GlobalId left = 0, most;
  for (GlobalId cell : distributed.CellIds())
    left += changed.CellExists(cell);
  PetscCallMPI(MPI_Allreduce(&left, &most, 1, MPI_INT64_T, MPI_MAX, distributed.Comm()));
  PetscMPIInt size;
  PetscCallMPI(MPI_Comm_size(distributed.Comm(), &size));
  unbalanced = (double)most > (1 + rebalance_tolerance) * (double)changed.CellCount() / size;
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// A scatter from a natural vector of the old lattice to one of `lattice`: each particle of
/// `lattice` takes the value at natural position from[n] of the old order. Collective.
PetscErrorCode CreateMigration(const DistributedLattice &lattice, Vec old_natural,
                               const std::vector<PetscInt> &from, VecScatter *scatter) {
  PetscFunctionBeginUser;
  Vec natural;
  PetscCall(lattice.CreateNaturalVector(&natural));
  PetscInt first;
  PetscCall(VecGetOwnershipRange(natural, &first, nullptr));
  IS from_set, to_set;
  PetscCall(
      ISCreateBlock(lattice.Comm(), 3, (PetscInt)from.size(), from.data(), PETSC_COPY_VALUES, &from_set));
  PetscCall(ISCreateStride(lattice.Comm(), 3 * (PetscInt)from.size(), first, 1, &to_set));
  PetscCall(VecScatterCreate(old_natural, from_set, natural, to_set, scatter));
  PetscCall(ISDestroy(&from_set));
  PetscCall(ISDestroy(&to_set));
  PetscCall(VecDestroy(&natural));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace

PetscErrorCode Simulation::ApplySavedTopology() {
  PetscFunctionBeginUser;
  PetscCall(CheckRemovalRegions(comm_, scene_, lattice_));
  topology_.Setup(scene_, IsRestart() ? restart_header_.topology_scalars : std::vector<double>{},
                  IsRestart() ? restart_header_.time : 0.0);
  if (!IsRestart()) PetscFunctionReturn(PETSC_SUCCESS);
  const CheckpointHeader &h = restart_header_;
  lattice_.RemoveCells(std::vector<GlobalId>(h.removed_cells.begin(), h.removed_cells.end()));
  lattice_.SeparateFaces(std::vector<GlobalId>(h.separated_faces.begin(), h.separated_faces.end()));
  PetscCheck(lattice_.CellCount() > 0, comm_, PETSC_ERR_USER_INPUT,
             "the checkpoint '%s' holds a lattice without cells: start a new run", restart_path_.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

namespace {

/// For each owned particle of `distributed` (the lattice `after` on the partition of `old`, the
/// distributed lattice of `before`), the local slot in `old` of its parent (-1 for a free slot).
/// With the partition kept, a particle's owner cell was a cell of this rank before the change, so
/// its parent is a particle (owned or ghost) of this rank in `old`.
PetscErrorCode ParentSlots(const mss::Lattice &before, const mss::Lattice &after,
                           const DistributedLattice &old, const DistributedLattice &distributed,
                           std::vector<PetscInt> &slots) {
  PetscFunctionBeginUser;
  const std::vector<GlobalId> &ids = distributed.ParticleIds();
  slots.assign(distributed.OwnedCount(), -1);
  for (PetscInt p = 0; p < distributed.OwnedCount(); ++p) {
    const GlobalId id = ids[p];
    if (id < 0) continue; // a free slot
    const bool own_parent = id < before.GridPointCount() && !before.IsSplitPoint(id);
    slots[p] = old.LocalSlot(own_parent ? id : before.ParentParticle(after, id));
    PetscCheck(slots[p] >= 0, PETSC_COMM_SELF, PETSC_ERR_PLIB,
               "the parent of particle %" PetscInt64_FMT " is not a particle of this rank", (PetscInt64)id);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// The state moved to `distributed` on the partition of `old`: each owned particle copies its
/// parent's values from this rank's part of the old vector (ghosts made current first).
PetscErrorCode MoveStateLocally(const mss::Lattice &before, const mss::Lattice &after,
                                const DistributedLattice &old, const DistributedLattice &distributed,
                                const std::vector<std::pair<std::string, Vec>> &state,
                                std::map<std::string, Vec> &moved) {
  PetscFunctionBeginUser;
  std::vector<PetscInt> slots;
  PetscCall(ParentSlots(before, after, old, distributed, slots));
  for (const auto &entry : state) {
    Vec local, vector;
    const PetscScalar *from;
    PetscScalar *to;
    PetscCall(VecGhostUpdateBegin(entry.second, INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(VecGhostUpdateEnd(entry.second, INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(distributed.CreateParticleVector(&vector));
    PetscCall(VecGhostGetLocalForm(entry.second, &local));
    PetscCall(VecGetArrayRead(local, &from));
    PetscCall(VecGetArray(vector, &to));
    for (size_t p = 0; p < slots.size(); ++p)
      for (int d = 0; d < 3 && slots[p] >= 0; ++d)
        to[3 * p + d] = from[3 * slots[p] + d];
    PetscCall(VecRestoreArray(vector, &to));
    PetscCall(VecRestoreArrayRead(local, &from));
    PetscCall(VecGhostRestoreLocalForm(entry.second, &local));
    PetscCall(VecGhostUpdateBegin(vector, INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(VecGhostUpdateEnd(vector, INSERT_VALUES, SCATTER_FORWARD));
    moved[entry.first] = vector;
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// The state moved to `distributed` on a new partition: through the natural orders of the old
/// lattice and the new one, each particle from its parent, with one scatter for every vector.
PetscErrorCode MoveStateThroughNaturalOrder(const mss::Lattice &before, const mss::Lattice &after,
                                            const DistributedLattice &old,
                                            const DistributedLattice &distributed,
                                            const std::vector<std::pair<std::string, Vec>> &state,
                                            std::map<std::string, Vec> &moved) {
  PetscFunctionBeginUser;
  if (state.empty()) PetscFunctionReturn(PETSC_SUCCESS);
  const DistributedLattice::IdRange ids = distributed.NaturalIds();
  std::vector<GlobalId> parents(ids.size());
  for (size_t n = 0; n < ids.size(); ++n)
    parents[n] = before.ParentParticle(after, ids[n]);
  std::vector<PetscInt> from;
  PetscCall(old.NaturalPositions(parents, from));
  Vec old_natural;
  PetscCall(old.CreateNaturalVector(&old_natural));
  VecScatter migration; // the same for every vector of the state
  PetscCall(CreateMigration(distributed, old_natural, from, &migration));
  for (const auto &entry : state) {
    Vec natural, vector;
    PetscCall(old.ToNatural(entry.second, old_natural));
    PetscCall(distributed.CreateNaturalVector(&natural));
    PetscCall(VecScatterBegin(migration, old_natural, natural, INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(VecScatterEnd(migration, old_natural, natural, INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(distributed.CreateParticleVector(&vector));
    PetscCall(distributed.FromNatural(natural, vector));
    PetscCall(VecGhostUpdateBegin(vector, INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(VecGhostUpdateEnd(vector, INSERT_VALUES, SCATTER_FORWARD));
    moved[entry.first] = vector;
    PetscCall(VecDestroy(&natural));
  }
  PetscCall(VecScatterDestroy(&migration));
  PetscCall(VecDestroy(&old_natural));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace

// The state moved to the particles of `distributed` (the lattice after the change), each from its
// parent in `before`: locally when the partition is kept, else through the natural orders. The
// result in restart_vectors_ (particle layout of the new lattice, ghosts current).
PetscErrorCode Simulation::MoveState(const mss::Lattice &before, const DistributedLattice &distributed,
                                     const std::vector<std::pair<std::string, Vec>> &state,
                                     bool repartitioned) {
  PetscFunctionBeginUser;
  std::map<std::string, Vec> moved; // the state may be the restart vectors themselves: replaced after
  if (repartitioned)
    PetscCall(MoveStateThroughNaturalOrder(before, lattice_, *distributed_, distributed, state, moved));
  else
    PetscCall(MoveStateLocally(before, lattice_, *distributed_, distributed, state, moved));
  for (auto &entry : restart_vectors_)
    PetscCall(VecDestroy(&entry.second));
  restart_vectors_.swap(moved);
  PetscFunctionReturn(PETSC_SUCCESS);
}

// The mechanical system on the new lattice (the live inputs' connections carry over) and the
// simulation's vectors, from the moved state as from a checkpoint.
PetscErrorCode Simulation::ReplaceSystem(std::unique_ptr<DistributedLattice> distributed,
                                         const CheckpointHeader &header, const ClassificationReuse &reuse) {
  PetscFunctionBeginUser;
  auto system = std::make_unique<MechanicalSystem>();
  PetscCall(system->Setup(*distributed, scene_, materials_, reuse));
  system->Tools().TakeInputs(system_->Tools());
  system_ = std::move(system);
  distributed_ = std::move(distributed);
  PetscCall(VecDestroy(&positions_));
  PetscCall(VecDestroy(&forces_));
  PetscCall(VecDestroy(&velocities_));
  PetscCall(distributed_->CreateParticleVector(&positions_));
  PetscCall(distributed_->CreateParticleVector(&forces_));
  restart_header_ = header;
  continuing_ = true;
  PetscCall(VecCopy(Restart().Vector("position"), positions_));
  if (!system_->Tools().Empty())
    PetscCall(system_->Tools().RestoreState(restart_vectors_, header.tool_scalars));
  if (frames_) PetscCall(frames_->ChangeMesh(*distributed_, system_->Model().ReferencePositions()));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::ChangeTopology(const TopologyChange &change, const CheckpointHeader &header,
                                          const std::vector<std::pair<std::string, Vec>> &state) {
  PetscFunctionBeginUser;
  PetscCall(PetscLogStagePush(stages_.setup));
  const double start = MPI_Wtime();
  PetscCall(distributed_->UpdateNaturalOrder()); // after separations in place
  const mss::Lattice before = lattice_;
  lattice_.RemoveCells(change.removed_cells);
  lattice_.SeparateFaces(change.separated_faces);
  PetscCheck(lattice_.CellCount() > 0, comm_, PETSC_ERR_USER_INPUT,
             "the removals left no cell of the body: make the remove_NAME regions smaller");
  // the partition is kept unless the change leaves a rank with over 10 % more cells than the mean
  bool rebalance = false;
  PetscCall(Unbalanced(*distributed_, lattice_, rebalance));
  auto distributed = std::make_unique<DistributedLattice>();
  distributed->ReserveSpareSlots(scene_.ChangesTopology());
  PetscCall(distributed->Setup(comm_, lattice_, scene_.partition_max_blocks,
                               rebalance ? nullptr : &distributed_->Partition()));
  PetscCall(MoveState(before, *distributed, state, rebalance));
  // on the same partition, the cells out of the change's reach keep their classification
  const std::vector<bool> changed =
      rebalance ? std::vector<bool>{} : before.CellsNearChange(change.removed_cells, change.separated_faces);
  PetscCall(
      ReplaceSystem(std::move(distributed), header,
                    rebalance ? ClassificationReuse{} : ClassificationReuse{&system_->Model(), &changed}));
  PetscCall(PetscLogStagePop());
  removed_in_place_ = false;
  topology_.ForgetTearCheck(); // a new system: its first check for tears measures every cell
  TopologyCounts &counts = topology_.Counts();
  if (change.Empty()) { // a set-up at a checkpoint after removals in place
    ++counts.checkpoint_setups;
    counts.checkpoint_setup_seconds += MPI_Wtime() - start;
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  ++counts.events;
  counts.removed_cells += before.CellCount() - lattice_.CellCount();
  counts.cut_faces += change.cut_faces;
  counts.torn_faces += change.torn_faces;
  counts.rebuild_seconds += MPI_Wtime() - start;
  if (rebalance) ++counts.rebalances, counts.rebalance_seconds += MPI_Wtime() - start;
  PetscCall(RecordTopology(header.time, MPI_Wtime() - start, rebalance, false));
  PetscFunctionReturn(PETSC_SUCCESS);
}

const BlockPartition *Simulation::SavedPartition() {
  const std::vector<double> &saved = restart_header_.partition;
  PetscMPIInt size;
  MPI_Comm_size(comm_, &size);
  if (!IsRestart() || saved.empty() || (int)saved[0] != size) return nullptr;
  saved_partition_ = BlockPartition::FromBlockRanks(lattice_, scene_.partition_max_blocks,
                                                    std::vector<int>(saved.begin() + 1, saved.end()));
  return saved_partition_.Empty() ? nullptr : &saved_partition_;
}

PetscErrorCode Simulation::RecordTopology(double time, double seconds, bool rebalanced, bool in_place) {
  PetscFunctionBeginUser;
  summary_.cells = distributed_->GlobalCellCount();
  summary_.particles = distributed_->GlobalParticleCount();
  const PartitionQuality &quality = distributed_->Quality();
  summary_.cells_per_rank_max = quality.cells_max;
  summary_.cells_per_rank_mean = quality.cells_mean;
  summary_.ghosts_per_rank_max = quality.ghosts_max;
  summary_.ghosts_per_rank_mean = quality.ghosts_mean;
  PetscCall(Print("mss: topology changed at t = %.6g: %lld cells, %lld particles, %lld separated faces "
                  "(cells/rank max %lld mean %.1f%s; %s in %.3f s)\n",
                  time, (long long)summary_.cells, (long long)summary_.particles,
                  (long long)lattice_.SeparatedFaces().size(), (long long)quality.cells_max,
                  quality.cells_mean, rebalanced ? ", partitioned anew" : "",
                  in_place ? "applied in place" : "rebuilt", seconds));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
