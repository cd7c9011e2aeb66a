// Cell loops over the distributed lattice calling the element kernels: set-up, forces and energy
// (the stiffness matrix: force_model_stiffness.cpp; volume statistics and cell fields:
// force_model_measures.cpp).
#include "simulation/force_model.hpp"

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

ForceModel::~ForceModel() {
  VecDestroy(&reference_);
  VecDestroy(&mass_);
  ISLocalToGlobalMappingDestroy(&local_to_global_);
}

PetscErrorCode ForceModel::Setup(const DistributedLattice &lattice, const Material &material,
                                 const Eigen::Vector3d &gravity) {
  PetscFunctionBeginUser;
  lattice_ = &lattice;
  material_ = material;
  constants_ = ComputeElementConstants(material, lattice.GetLattice().Spacing());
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
    const auto index = lattice.GetLattice().ParticleIndex(ids[p]);
    const auto position = lattice.GetLattice().ParticlePosition(index[0], index[1], index[2]);
    for (int d = 0; d < 3; ++d)
      values[3 * p + d] = position[d];
  }
  PetscCall(VecRestoreArray(local, &values));
  PetscCall(VecGhostRestoreLocalForm(reference_, &local));

  // Lumped mass: each cell gives rho l^3 / 8 to each corner; ghost shares go to their owners.
  PetscCall(lattice.CreateParticleVector(&mass_));
  PetscCall(VecGhostGetLocalForm(mass_, &local));
  PetscCall(VecGetArray(local, &values));
  const auto &corners = lattice.Corners();
  for (PetscInt c = 0; c < lattice.LocalCellCount(); ++c)
    for (int a = 0; a < corner_count; ++a)
      for (int d = 0; d < 3; ++d)
        values[3 * corners[8 * c + a] + d] += constants_.corner_mass;
  PetscCall(VecRestoreArray(local, &values));
  PetscCall(VecGhostRestoreLocalForm(mass_, &local));
  PetscCall(VecGhostUpdateBegin(mass_, ADD_VALUES, SCATTER_REVERSE));
  PetscCall(VecGhostUpdateEnd(mass_, ADD_VALUES, SCATTER_REVERSE));
  ClassifyCells();
  PetscFunctionReturn(PETSC_SUCCESS);
}

void ForceModel::ClassifyCells() {
  const mss::Lattice &grid = lattice_->GetLattice();
  const auto &ids = lattice_->CellIds();
  const PetscInt *corners = lattice_->Corners().data();
  std::vector<PetscInt> interior, boundary;
  std::vector<std::array<unsigned char, element_spring_count>> multiplicity; // per boundary cell
  std::vector<std::uint32_t> pattern; // per boundary cell: bit s set when it owns spring s
  for (PetscInt c = 0; c < lattice_->LocalCellCount(); ++c) {
    const auto index = grid.CellIndex(ids[c]);
    bool is_interior = true;
    for (int dk = -1; dk <= 1 && is_interior; ++dk)
      for (int dj = -1; dj <= 1 && is_interior; ++dj)
        for (int di = -1; di <= 1 && is_interior; ++di)
          is_interior = grid.CellExists(index[0] + di, index[1] + dj, index[2] + dk);
    if (is_interior) {
      interior.push_back(c);
      continue;
    }
    boundary.push_back(c);
    std::array<unsigned char, element_spring_count> counts{};
    std::uint32_t owned = 0;
    for (int s = 0; s < element_spring_count; ++s) {
      const ElementSpring &spring = element_springs[s];
      // The cells sharing the spring: offsets 0 or SharingDirection along each axis.
      const int direction[3] = {SharingDirection(spring, 0), SharingDirection(spring, 1),
                                SharingDirection(spring, 2)};
      int existing = 0;
      bool owner = true;
      for (int ok = 0; ok <= (direction[2] != 0); ++ok)
        for (int oj = 0; oj <= (direction[1] != 0); ++oj)
          for (int oi = 0; oi <= (direction[0] != 0); ++oi) {
            const GlobalId i = index[0] + oi * direction[0], j = index[1] + oj * direction[1],
                           k = index[2] + ok * direction[2];
            if (!grid.CellExists(i, j, k)) continue;
            ++existing;
            if (grid.CellId(i, j, k) < ids[c]) owner = false;
          }
      counts[s] = owner ? (unsigned char)existing : 0;
      if (counts[s]) owned |= 1u << s;
    }
    multiplicity.push_back(counts);
    pattern.push_back(owned);
  }
  // Boundary cells sorted by the springs they own (stably: lattice order within a pattern), so
  // that the cells of a batch evaluate the same springs and rows along a face stay together.
  std::vector<size_t> order(boundary.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return pattern[a] < pattern[b]; });

  // Whether local cells first .. first + 7 are neighbours along i (corner 0 of each is corner 1
  // of the one before) whose corners are consecutive particles.
  auto contiguous_row = [&](PetscInt first) {
    for (PetscInt c = 1; c < cell_batch; ++c) {
      if (corners[8 * (first + c)] != corners[8 * (first + c - 1) + 1]) return false;
      for (int a = 0; a < corner_count; ++a)
        if (corners[8 * (first + c) + a] != corners[8 * first + a] + c) return false;
    }
    return true;
  };
  // Splits a list of cells into row batches (8 consecutive entries with consecutive ids, one
  // pattern, contiguous corners) and the rest, in order.
  auto split = [&](const std::vector<PetscInt> &cells, const std::vector<std::uint32_t> &patterns,
                   CellBatches &batches, const std::vector<size_t> &source) {
    batches = CellBatches{};
    for (size_t n = 0; n < cells.size();) {
      const PetscInt first = cells[n];
      bool row = n + cell_batch <= cells.size() && cells[n + cell_batch - 1] == first + cell_batch - 1 &&
                 contiguous_row(first);
      for (size_t m = 1; row && !patterns.empty() && m < (size_t)cell_batch; ++m)
        row = patterns[n + m] == patterns[n];
      const size_t taken = row ? cell_batch : 1;
      (row ? batches.rows : batches.cells).push_back(first);
      for (size_t m = n; m < n + taken && !source.empty(); ++m) {
        auto &target = row ? batches.row_multiplicity : batches.multiplicity;
        target.insert(target.end(), multiplicity[source[m]].begin(), multiplicity[source[m]].end());
      }
      n += taken;
    }
  };
  split(interior, {}, interior_, {});
  std::vector<PetscInt> sorted(boundary.size());
  std::vector<std::uint32_t> sorted_pattern(boundary.size());
  for (size_t n = 0; n < order.size(); ++n)
    sorted[n] = boundary[order[n]], sorted_pattern[n] = pattern[order[n]];
  split(sorted, sorted_pattern, boundary_, order);
}

std::vector<std::string> ForceModel::ActiveTerms() const {
  std::vector<std::string> terms = {"springs"};
  if (constants_.face_stiffness == 0.0) terms.back() = "springs_without_face_diagonals";
  if (HasVolumeCorrection()) terms.push_back("volume_correction");
  if (has_gravity_) terms.push_back("gravity");
  return terms;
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
  PetscCall(VecSet(force_local, 0.0));
  PetscCall(VecGetArrayRead(position_local, &x));
  PetscCall(VecGetArray(force_local, &f));
  const PetscInt cell_count = lattice_->LocalCellCount();
  double energies[3] = {0, 0, 0};
  BatchForceArguments arguments;
  arguments.constants = &constants_;
  arguments.positions = x;
  arguments.corners = lattice_->Corners().data();
  arguments.interior = &interior_;
  arguments.boundary = &boundary_;
  arguments.pressure = cell_pressure;
  arguments.forces = f;
  arguments.energies = energy ? energies : nullptr;
  AddAllBatchForces(ActiveSimdPath(), arguments);
  PetscCall(VecRestoreArray(force_local, &f));
  PetscCall(VecRestoreArrayRead(position_local, &x));
  PetscCall(VecGhostRestoreLocalForm(forces, &force_local));
  PetscCall(VecGhostRestoreLocalForm(positions, &position_local));
  PetscCall(PetscLogFlops(400.0 * cell_count));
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
    for (PetscInt q = 0; q < 3 * lattice_->OwnedCount(); ++q) {
      const double weight = mass[q] * scaled_gravity_[q % 3];
      f[q] += weight;
      energies[2] -= weight * owned_positions[q];
    }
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

PetscErrorCode ForceModel::ComputeEnergy(Vec positions, ModelEnergy &energy) const {
  PetscFunctionBeginUser;
  double energies[3] = {0, 0, 0};
  PetscCall(VisitCells(*lattice_, positions, [&](PetscInt, const ElementVectors &element) {
    energies[0] += SpringElementEnergy(constants_, element);
    if (constants_.has_volume_correction) energies[1] += VolumeElementEnergy(constants_, element);
    if (has_gravity_) energies[2] -= constants_.corner_mass * scaled_gravity_.dot(element.rowwise().sum());
    return PETSC_SUCCESS;
  }));
  double total[3];
  PetscCallMPI(MPI_Allreduce(energies, total, 3, MPI_DOUBLE, MPI_SUM, lattice_->Comm()));
  energy.spring = total[0], energy.volume = total[1], energy.gravity = total[2];
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
