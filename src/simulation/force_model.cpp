// Cell loops over the distributed lattice calling the element kernels: set-up, forces and energy
// (the stiffness matrix: force_model_stiffness.cpp; volume statistics and cell fields:
// force_model_measures.cpp).
#include "simulation/force_model.hpp"

#include "simulation/force_batch_layout.hpp"
#include "simulation/force_model_classification.hpp"

#include "simulation/cell_visitor.hpp"

#include "model/batched_forces.hpp"
#include "model/element_topology.hpp"
#include "model/gravity_element.hpp"
#include "model/spring_element.hpp"
#include "model/volume_element.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <type_traits>

namespace mss {

const ModelEvents &GetModelEvents() {
  static ModelEvents events;
  static bool registered = false;
  if (!registered) {
    PetscClassId class_id;
    PetscClassIdRegister("MassSpring", &class_id);
    PetscLogEventRegister("MssForce", class_id, &events.force);
    PetscLogEventRegister("MssJacobian", class_id, &events.jacobian);
    PetscLogEventRegister("MssGhostExchange", class_id, &events.ghost_exchange);
    registered = true;
  }
  return events;
}

ForceModel::ForceModel() = default;

ForceModel::~ForceModel() {
  VecDestroy(&reference_);
  VecDestroy(&mass_);
  ISLocalToGlobalMappingDestroy(&local_to_global_);
}

PetscErrorCode ForceModel::Setup(const DistributedLattice &lattice, const std::vector<Material> &materials,
                                 const Eigen::Vector3d &gravity) {
  return Setup(lattice, materials, gravity, ClassificationReuse{});
}

PetscErrorCode ForceModel::Setup(const DistributedLattice &lattice, const std::vector<Material> &materials,
                                 const Eigen::Vector3d &gravity, const ClassificationReuse &reuse) {
  PetscFunctionBeginUser;
  PetscCheck(materials.size() == lattice.GetLattice().Labels().size() && !materials.empty(), lattice.Comm(),
             PETSC_ERR_ARG_SIZ, "one material per label of the lattice");
  lattice_ = &lattice;
  materials_ = materials;
  constants_.clear();
  for (const Material &material : materials)
    constants_.push_back(ComputeElementConstants(material, lattice.GetLattice().Spacing()));
  label_materials_ = LabelMaterials();
  cell_materials_.resize(lattice.LocalCellCount());
  for (PetscInt c = 0; c < lattice.LocalCellCount(); ++c)
    cell_materials_[c] = label_materials_[lattice.GetLattice().Label(lattice.CellIds()[c])];
  gravity_ = gravity;
  scaled_gravity_ = gravity;
  has_gravity_ = gravity.squaredNorm() > 0;
  (void)GetModelEvents();

  PetscCall(lattice.CreateParticleVector(&reference_));
  Vec local;
  PetscScalar *values;
  PetscCall(VecGhostGetLocalForm(reference_, &local));
  PetscCall(VecGetArray(local, &values));
  const auto &ids = lattice.ParticleIds();
  for (PetscInt p = 0; p < lattice.LocalCount(); ++p) {
    if (ids[p] < 0) continue; // a free slot
    const auto index = lattice.GetLattice().ParticleIndex(ids[p]);
    const auto position = lattice.GetLattice().ParticlePosition(index[0], index[1], index[2]);
    for (int d = 0; d < 3; ++d)
      values[3 * p + d] = position[d];
  }
  PetscCall(VecRestoreArray(local, &values));
  PetscCall(VecGhostRestoreLocalForm(reference_, &local));

  // Lumped mass: each cell gives rho l^3 / 8 of its material to each corner; ghost shares go to
  // their owners.
  PetscCall(lattice.CreateParticleVector(&mass_));
  PetscCall(VecGhostGetLocalForm(mass_, &local));
  PetscCall(VecGetArray(local, &values));
  const auto &corners = lattice.Corners();
  for (PetscInt c = 0; c < lattice.LocalCellCount(); ++c)
    for (int a = 0; a < corner_count; ++a)
      for (int d = 0; d < 3; ++d)
        values[3 * corners[8 * c + a] + d] += Constants(c).corner_mass;
  PetscCall(VecRestoreArray(local, &values));
  PetscCall(VecGhostRestoreLocalForm(mass_, &local));
  PetscCall(VecGhostUpdateBegin(mass_, ADD_VALUES, SCATTER_REVERSE));
  PetscCall(VecGhostUpdateEnd(mass_, ADD_VALUES, SCATTER_REVERSE));
  if (lattice.HasSpareSlots() && lattice.GetLattice().HasTopologyChanges()) {
    std::vector<PetscInt> split; // the particles of split lattice points: as after a separation
    for (PetscInt p = 0; p < lattice.LocalCount(); ++p)
      if (ids[p] >= lattice.GetLattice().GridPointCount() ||
          (ids[p] >= 0 && lattice.GetLattice().IsSplitPoint(ids[p])))
        split.push_back(p);
    PetscCall(SetSplitPointMasses(split));
  }
  ClassifyCells(reuse);
  PetscFunctionReturn(PETSC_SUCCESS);
}

std::vector<std::uint16_t> ForceModel::LabelMaterials() const {
  std::vector<std::uint16_t> table(65536, 0);
  const std::vector<CellLabel> &labels = lattice_->GetLattice().Labels();
  for (size_t n = 0; n < labels.size(); ++n)
    table[labels[n]] = (std::uint16_t)n;
  return table;
}

bool ForceModel::HasVolumeCorrection() const {
  return std::any_of(constants_.begin(), constants_.end(),
                     [](const ElementConstants &constants) { return constants.has_volume_correction; });
}

namespace {

/// Calls visit(i, j, k) for the up to 4 cells that share `spring` of cell `index` (offsets 0 or
/// SharingDirection along each axis), the cell itself first.
template <typename Visit>
void ForEachSharingCell(const std::array<GlobalId, 3> &index, const ElementSpring &spring, Visit &&visit) {
  const int direction[3] = {SharingDirection(spring, 0), SharingDirection(spring, 1),
                            SharingDirection(spring, 2)};
  for (int ok = 0; ok <= (direction[2] != 0); ++ok)
    for (int oj = 0; oj <= (direction[1] != 0); ++oj)
      for (int oi = 0; oi <= (direction[0] != 0); ++oi)
        visit(index[0] + oi * direction[0], index[1] + oj * direction[1], index[2] + ok * direction[2]);
}

/// Whether a corner of the cell at `index` is a lattice point split by a separated face.
bool HasSplitCorner(const Lattice &grid, const std::array<GlobalId, 3> &index) {
  if (!grid.HasTopologyChanges()) return false;
  for (int a = 0; a < corner_count; ++a)
    if (grid.IsSplitPoint(index[0] + CornerOffset(a, 0), index[1] + CornerOffset(a, 1),
                          index[2] + CornerOffset(a, 2)))
      return true;
  return false;
}

/// Interior: all 26 neighbours exist (so the cell owns just interior_springs) and the cells
/// sharing those springs have the cell's label (so each spring has the bulk stiffness of its kind).
bool IsInteriorCell(const Lattice &grid, const std::array<GlobalId, 3> &index, CellLabel label,
                    bool with_splits) {
  const std::array<GlobalId, 3> &n = grid.Cells();
  for (int axis = 0; axis < 3; ++axis)
    if (index[axis] == 0 || index[axis] + 1 == n[axis]) return false; // on the box's boundary
  if (!grid.IsFullBox())
    for (int dk = -1; dk <= 1; ++dk)
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di)
          if (!grid.CellExists(index[0] + di, index[1] + dj, index[2] + dk)) return false;
  if (with_splits && HasSplitCorner(grid, index)) return false; // its springs there are not the bulk's
  if (grid.Labels().size() == 1) return true;                   // one label: every existing cell has it
  bool same = true;
  for (const int s : interior_springs)
    ForEachSharingCell(index, element_springs[s],
                       [&](GlobalId i, GlobalId j, GlobalId k) { same &= grid.Label(i, j, k) == label; });
  return same;
}

/// Whether cell (i, j, k), which holds the lattice points of `spring` of the cell at `index`,
/// joins the same two particles there (a separated face may have split one of them).
bool SharesSpringParticles(const Lattice &grid, const std::array<GlobalId, 3> &index,
                           const ElementSpring &spring, GlobalId i, GlobalId j, GlobalId k) {
  const GlobalId other[3] = {i, j, k};
  for (const int corner : {spring.first, spring.second}) {
    int flipped = corner; // the same lattice point's corner in the other cell
    for (int axis = 0; axis < 3; ++axis)
      if (other[axis] != index[axis]) flipped ^= 1 << axis;
    if (grid.CornerParticle(i, j, k, flipped) != grid.CornerParticle(index[0], index[1], index[2], corner))
      return false;
  }
  return true;
}

/// The springs a non-interior cell owns (it has the lowest id among the cells sharing them):
/// their multiplicity and summed stiffness, the bit pattern of the owned springs, and whether an
/// owned spring joins cells of different labels.
OwnedSprings CellOwnedSprings(const Lattice &grid, const std::array<GlobalId, 3> &index, GlobalId id,
                              const std::vector<ElementConstants> &constants,
                              const std::vector<std::uint16_t> &label_materials, bool with_splits,
                              std::uint32_t &pattern, bool &mixed) {
  OwnedSprings owned;
  const CellLabel label = grid.Label(index[0], index[1], index[2]);
  pattern = 0, mixed = false;
  // without a split corner every cell sharing a spring joins the same two particles
  const bool split = with_splits && HasSplitCorner(grid, index);
  for (int s = 0; s < element_spring_count; ++s) {
    const ElementSpring &spring = element_springs[s];
    int existing = 0;
    bool owner = true, one_material = true;
    double stiffness = 0;
    ForEachSharingCell(index, spring, [&](GlobalId i, GlobalId j, GlobalId k) {
      const CellLabel other = grid.Label(i, j, k);
      if (other == 0) return;
      if (split && !SharesSpringParticles(grid, index, spring, i, j, k)) return;
      ++existing;
      stiffness += SpringShares(constants[label_materials[other]])[(int)spring.kind];
      one_material &= other == label;
      owner &= grid.CellId(i, j, k) >= id;
    });
    if (!owner) continue;
    owned.multiplicity[s] = (unsigned char)existing;
    owned.stiffness[s] = stiffness;
    if (existing) pattern |= 1u << s;
    mixed |= !one_material;
  }
  return owned;
}

} // namespace

void ForceModel::ClassifyCell(const std::array<GlobalId, 3> &index, GlobalId id, PetscInt c, bool with_splits,
                              Classification &found) const {
  const mss::Lattice &grid = lattice_->GetLattice();
  const std::uint64_t material = cell_materials_[c];
  if (IsInteriorCell(grid, index, grid.Label(index[0], index[1], index[2]), with_splits)) {
    found.cell_class.push_back(CellClass::interior), found.key.push_back(material << 32);
    found.entry.push_back(-1);
    return;
  }
  std::uint32_t pattern;
  bool mixed;
  found.springs.push_back(
      CellOwnedSprings(grid, index, id, constants_, label_materials_, with_splits, pattern, mixed));
  found.cell_class.push_back(mixed ? CellClass::interface : CellClass::boundary);
  found.key.push_back(material << 32 | pattern);
  found.entry.push_back((std::int32_t)found.springs.size() - 1);
}

void ForceModel::FindClassification(const ClassificationReuse &reuse, bool with_splits,
                                    Classification &found) const {
  const mss::Lattice &grid = lattice_->GetLattice();
  const auto &ids = lattice_->CellIds();
  const size_t count = ids.size();
  found.cell_class.reserve(count), found.key.reserve(count), found.entry.reserve(count);
  // the previous model's cells, sorted like ours: walked along to find the cells to copy
  const Classification *previous = reuse.previous ? reuse.previous->classification_.get() : nullptr;
  const std::vector<GlobalId> *previous_ids = previous ? &reuse.previous->lattice_->CellIds() : nullptr;
  size_t cursor = 0;
  std::array<GlobalId, 3> index = {0, 0, 0};
  GlobalId indexed = -2; // the cell whose lattice index `index` holds
  for (size_t c = 0; c < count; ++c) {
    if (previous && !(*reuse.changed)[ids[c]]) { // out of the change's reach: as before
      while (cursor < previous_ids->size() && (*previous_ids)[cursor] < ids[c])
        ++cursor;
      if (cursor < previous_ids->size() && (*previous_ids)[cursor] == ids[c]) {
        const std::int32_t entry = previous->entry[cursor];
        found.cell_class.push_back(previous->cell_class[cursor]), found.key.push_back(previous->key[cursor]);
        found.entry.push_back(entry < 0 ? -1 : (std::int32_t)found.springs.size());
        if (entry >= 0) found.springs.push_back(previous->springs[entry]);
        continue;
      }
    }
    // the next cell along x: its index without divisions
    if (ids[c] == indexed + 1 && index[0] + 1 < grid.Cells()[0])
      ++index[0];
    else
      index = grid.CellIndex(ids[c]);
    indexed = ids[c];
    ClassifyCell(index, ids[c], (PetscInt)c, with_splits, found);
  }
}

void ForceModel::ClassifyCells(const ClassificationReuse &reuse) {
  auto classification = std::make_unique<Classification>();
  Classification &found = *classification;
  // With spare slots the batches are those of the lattice without its separations, which then
  // take the cells they reach out into batches of their own (force_model_separation.cpp): the
  // same batches whether the separations came before the set-up or after it.
  const bool separations_apart = lattice_->HasSpareSlots();
  FindClassification(reuse, !separations_apart, found);
  const size_t count = found.cell_class.size();
  const PetscInt *corners = lattice_->BaseCorners().data();
  // With AVX-512 a row batch stays in registers from load to store and costs half a gathered one:
  // every run of cells along i is cut into row batches. Where the corners pass through memory
  // anyway (AVX2, SSE2) a gathered batch costs little more than a row, and a row's last batch,
  // shifted back over lanes of the batch before, wastes them: there rows are 8 cells of one class
  // and spring pattern (BuildBatches), the rest gathered.
  const bool runs_in_rows = ActiveSimdPath() == SimdPath::avx512;
  std::vector<bool> in_row(count, false);
  rows_ = RowBatches{};
  if (runs_in_rows)
    BuildRowBatches(found.cell_class, found.key, found.entry, found.springs, cell_materials_, corners, rows_,
                    in_row);
  ScheduleForceZeroing(corners, lattice_->LocalCount(), rows_);
  std::vector<ClassEntry> interior, boundary, interface;
  non_interior_cells_.clear();
  non_interior_stale_ = false;
  for (size_t c = 0; c < count; ++c) {
    if (found.cell_class[c] != CellClass::interior) non_interior_cells_.push_back((PetscInt)c);
    if (in_row[c]) continue;
    const ClassEntry entry = {(PetscInt)c, found.key[c], (size_t)std::max(found.entry[c], 0)};
    switch (found.cell_class[c]) {
    case CellClass::interior:
      interior.push_back(entry);
      break;
    case CellClass::boundary:
      boundary.push_back(entry);
      break;
    default:
      interface.push_back(entry);
    }
  }
  // Non-interior cells sorted by material and the springs they own (stably: lattice order
  // within a pattern), so that the cells of a batch evaluate the same springs and rows along a
  // face stay together.
  for (auto *list : {&boundary, &interface})
    std::stable_sort(list->begin(), list->end(),
                     [](const ClassEntry &a, const ClassEntry &b) { return a.key < b.key; });
  BuildBatches(interior, found.springs, corners, CellClass::interior, !runs_in_rows, interior_);
  BuildBatches(boundary, found.springs, corners, CellClass::boundary, !runs_in_rows, boundary_);
  BuildBatches(interface, found.springs, corners, CellClass::interface, true, interface_);
  reached_cells_.clear();
  reached_classification_ = std::make_unique<Classification>();
  reached_interior_ = reached_boundary_ = reached_interface_ = CellBatches{};
  if (separations_apart) {
    IndexBatches();
    base_non_interior_cells_ = non_interior_cells_;
    const mss::Lattice &grid = lattice_->GetLattice();
    std::vector<PetscInt> split; // the cells with a corner at a split lattice point
    if (!grid.SeparatedFaces().empty())
      for (size_t c = 0; c < count; ++c)
        if (HasSplitCorner(grid, grid.CellIndex(lattice_->CellIds()[c]))) split.push_back((PetscInt)c);
    if (!split.empty()) SeparateCells(split);
  }
  if (keep_classification_)
    classification_ = std::move(classification);
  else
    classification_.reset();
}

size_t ForceModel::CellsInRowBatches() const {
  size_t cells = 0;
  for (const CellBatches *batches : {&interior_, &boundary_, &interface_})
    for (size_t r = 0; r < batches->rows.size(); ++r)
      cells += batches->row_skipped.empty() || !batches->row_skipped[r] ? cell_batch : 0;
  for (size_t r = 0; r < rows_.count.size(); ++r)
    cells += rows_.kind[r] != RowBatches::skipped ? rows_.count[r] : 0;
  return cells;
}

std::vector<std::string> ForceModel::ActiveTerms() const {
  std::vector<std::string> terms = {"springs"};
  if (!materials_.front().face_diagonals) terms.back() = "springs_without_face_diagonals";
  if (HasVolumeCorrection()) terms.push_back("volume_correction");
  if (has_gravity_) terms.push_back("gravity");
  return terms;
}

void ForceModel::CellForces(const PetscScalar *x, PetscScalar *f, double *energies,
                            const double *cell_pressure) const {
  BatchForceArguments arguments;
  arguments.constants = constants_.data();
  arguments.positions = x;
  arguments.corners = lattice_->Corners().data();
  arguments.rows = &rows_;
  arguments.interior = &interior_;
  arguments.boundary = &boundary_;
  arguments.interface = &interface_;
  arguments.reached[0] = &reached_interior_;
  arguments.reached[1] = &reached_boundary_;
  arguments.reached[2] = &reached_interface_;
  arguments.pressure = cell_pressure;
  arguments.forces = f;
  arguments.energies = energies;
  AllBatchForces(ActiveSimdPath(), arguments);
}

double ForceModel::GravityEnergy(const PetscScalar *mass, const PetscScalar *owned_positions) const {
  const double g[3] = {scaled_gravity_[0], scaled_gravity_[1], scaled_gravity_[2]};
  double energy = 0;
  for (PetscInt p = 0; p < lattice_->OwnedCount(); ++p)
    for (int d = 0; d < 3; ++d)
      energy -= mass[3 * p + d] * g[d] * owned_positions[3 * p + d];
  return energy;
}

PetscErrorCode ForceModel::ComputeForces(Vec positions, Vec forces, ModelEnergy *energy,
                                         const double *cell_pressure) const {
  Vec position_local, force_local;
  const PetscScalar *x;
  PetscScalar *f;
  PetscFunctionBeginUser;
  PetscCall(ExchangeGhostPositions(positions));
  PetscCall(PetscLogEventBegin(GetModelEvents().force, 0, 0, 0, 0));
  PetscCall(VecGhostGetLocalForm(positions, &position_local));
  PetscCall(VecGhostGetLocalForm(forces, &force_local));
  PetscCall(VecGetArrayRead(position_local, &x));
  PetscCall(VecGetArray(force_local, &f));
  double energies[3] = {0, 0, 0};
  CellForces(x, f, energy ? energies : nullptr, cell_pressure);
  PetscCall(VecRestoreArray(force_local, &f));
  PetscCall(VecRestoreArrayRead(position_local, &x));
  PetscCall(VecGhostRestoreLocalForm(forces, &force_local));
  PetscCall(VecGhostRestoreLocalForm(positions, &position_local));
  PetscCall(PetscLogFlops(400.0 * lattice_->LocalCellCount()));
  PetscCall(PetscLogEventEnd(GetModelEvents().force, 0, 0, 0, 0));
  PetscCall(PetscLogEventBegin(GetModelEvents().ghost_exchange, 0, 0, 0, 0));
  PetscCall(VecGhostUpdateBegin(forces, ADD_VALUES, SCATTER_REVERSE));
  PetscCall(VecGhostUpdateEnd(forces, ADD_VALUES, SCATTER_REVERSE));
  PetscCall(PetscLogEventEnd(GetModelEvents().ghost_exchange, 0, 0, 0, 0));
  if (has_gravity_) { // weight m g of every owned particle; potential energy -m g . x
    const PetscScalar *mass, *owned_positions;
    PetscCall(VecGetArrayRead(mass_, &mass));
    PetscCall(VecGetArrayRead(positions, &owned_positions));
    PetscCall(VecGetArray(forces, &f));
    const double g[3] = {scaled_gravity_[0], scaled_gravity_[1], scaled_gravity_[2]};
    for (PetscInt p = 0; p < lattice_->OwnedCount(); ++p)
      for (int d = 0; d < 3; ++d)
        f[3 * p + d] += mass[3 * p + d] * g[d];
    // a separate pass: the sum's chain of additions would slow the forces' loop
    if (energy) energies[2] = GravityEnergy(mass, owned_positions);
    PetscCall(VecRestoreArray(forces, &f));
    PetscCall(VecRestoreArrayRead(positions, &owned_positions));
    PetscCall(VecRestoreArrayRead(mass_, &mass));
  }
  if (energy) {
    double total[3];
    PetscCallMPI(MPI_Allreduce(energies, total, 3, MPI_DOUBLE, MPI_SUM, lattice_->Comm()));
    energy->spring = total[0], energy->volume = total[1], energy->gravity = total[2];
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

// The hot loop's energies (its forces go to a scratch array, neither exchanged nor kept).
PetscErrorCode ForceModel::ComputeEnergy(Vec positions, ModelEnergy &energy) const {
  Vec position_local;
  const PetscScalar *x;
  PetscFunctionBeginUser;
  PetscCall(ExchangeGhostPositions(positions));
  PetscCall(VecGhostGetLocalForm(positions, &position_local));
  PetscCall(VecGetArrayRead(position_local, &x));
  std::vector<double> scratch(3 * (size_t)lattice_->LocalCount(), 0.0);
  double energies[3] = {0, 0, 0};
  CellForces(x, scratch.data(), energies, nullptr);
  PetscCall(VecRestoreArrayRead(position_local, &x));
  PetscCall(VecGhostRestoreLocalForm(positions, &position_local));
  if (has_gravity_) {
    const PetscScalar *mass, *owned_positions;
    PetscCall(VecGetArrayRead(mass_, &mass));
    PetscCall(VecGetArrayRead(positions, &owned_positions));
    energies[2] = GravityEnergy(mass, owned_positions);
    PetscCall(VecRestoreArrayRead(positions, &owned_positions));
    PetscCall(VecRestoreArrayRead(mass_, &mass));
  }
  double total[3];
  PetscCallMPI(MPI_Allreduce(energies, total, 3, MPI_DOUBLE, MPI_SUM, lattice_->Comm()));
  energy.spring = total[0], energy.volume = total[1], energy.gravity = total[2];
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
