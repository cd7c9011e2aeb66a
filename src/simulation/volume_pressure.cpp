// The cell pressure unknowns of the implicit volume term (see volume_pressure.hpp).
#include "simulation/volume_pressure.hpp"

#include "simulation/cell_visitor.hpp"
#include "simulation/integrator_choice.hpp"
#include "solvers/direct_solver.hpp"

#include "model/element_topology.hpp"
#include "model/volume_element.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace mss {

namespace {

constexpr int neighbour_count = 27; ///< a cell and the cells sharing a particle with it

int NeighbourSlot(int di, int dj, int dk) {
  return (di + 1) + 3 * (dj + 1) + 9 * (dk + 1);
}

} // namespace

VolumePressure::~VolumePressure() {
  VecDestroy(&pressure_);
  VecDestroy(&gradient_scale_);
  VecDestroy(&scaled_residual_);
  VecDestroy(&inverse_mass_);
  MatDestroy(&preconditioner_);
  KSPDestroy(&solver_);
}

PetscErrorCode VolumePressure::Setup(const MechanicalSystem &system) {
  const DistributedLattice &lattice = system.Lattice();
  PetscFunctionBeginUser;
  system_ = &system;
  PetscCheck(
      CanTreatVolumeImplicitly(system.Model().MaterialConstants()), lattice.Comm(), PETSC_ERR_USER_INPUT,
      "ts_type implicit_volume treats the volume correction implicitly, which needs material_nu > 0.25 "
      "and material_volume_correction true in every material: use ts_type verlet for this scene");
  compliance_.resize(lattice.LocalCellCount());
  for (PetscInt c = 0; c < lattice.LocalCellCount(); ++c)
    compliance_[c] = 1.0 / system.Model().Constants(c).volume_energy_scale;
  PetscCall(VecCreateMPI(lattice.Comm(), lattice.LocalCellCount(), PETSC_DETERMINE, &pressure_));
  PetscCall(VecSet(pressure_, 0.0));
  PetscCall(VecDuplicate(pressure_, &gradient_scale_));
  PetscCall(VecSet(gradient_scale_, 1.0));
  PetscCall(VecDuplicate(pressure_, &scaled_residual_));
  gradients_.assign(24 * (size_t)lattice.LocalCellCount(), 0.0);

  PetscCall(lattice.CreateParticleVector(&inverse_mass_));
  PetscCall(SetInverseMass());
  PetscCall(BuildPattern());

  PetscCall(KSPCreate(lattice.Comm(), &solver_));
  PetscCall(KSPSetOptionsPrefix(solver_, "pressure_"));
  if (lattice.GlobalCellCount() <= pressure_direct_cell_limit)
    PetscCall(SetDirectSolver(solver_, true, MATSOLVERCHOLMOD));
  else { // one algebraic multigrid V-cycle as P^-1: the Newton iterations stay fixed in number
    PC pc;
    PetscCall(KSPSetType(solver_, KSPPREONLY));
    PetscCall(KSPGetPC(solver_, &pc));
    PetscCall(PCSetType(pc, PCGAMG));
  }
  PetscCall(SetDirectSolverFromOptions(solver_));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Rows of G0 W G0^T for the local cells: the rest gradient of corner a is (l^2 / 4) (s_i, s_j, s_k)
// with the corner's sides, so entry (c, d) sums, over the particles c and d share, the products
// of their corners' side vectors weighted by the particle's inverse masses.
PetscErrorCode VolumePressure::BuildPattern() {
  const DistributedLattice &lattice = system_->Lattice();
  const Lattice &grid = lattice.GetLattice();
  const PetscInt cells = lattice.LocalCellCount();
  const double quarter_area = 0.25 * grid.Spacing() * grid.Spacing();
  PetscInt first;
  PetscFunctionBeginUser;
  PetscCall(VecGetOwnershipRange(pressure_, &first, nullptr));
  columns_.assign(neighbour_count * (size_t)cells, -1);
  couplings_.assign(neighbour_count * (size_t)cells, 0.0);

  Vec local;
  const PetscScalar *weight;
  PetscCall(VecGhostGetLocalForm(inverse_mass_, &local));
  PetscCall(VecGetArrayRead(local, &weight));
  const PetscInt *corners = lattice.Corners().data();
  for (PetscInt c = 0; c < cells; ++c) {
    const auto index = grid.CellIndex(lattice.CellIds()[c]);
    for (int a = 0; a < corner_count; ++a) {
      const PetscScalar *w = weight + 3 * corners[8 * c + a];
      const int offset[3] = {CornerOffset(a, 0), CornerOffset(a, 1), CornerOffset(a, 2)};
      for (int u = 0; u < corner_count; ++u) { // the cells around the particle
        const int d[3] = {offset[0] - 1 + CornerOffset(u, 0), offset[1] - 1 + CornerOffset(u, 1),
                          offset[2] - 1 + CornerOffset(u, 2)};
        if (!grid.CellExists(index[0] + d[0], index[1] + d[1], index[2] + d[2])) continue;
        const int b = 7 - u;             // the particle's corner in that cell
        if (grid.HasTopologyChanges() && // a separated face between them: another particle there
            grid.CornerParticle(index[0] + d[0], index[1] + d[1], index[2] + d[2], b) !=
                grid.CornerParticle(index[0], index[1], index[2], a))
          continue;
        double product = 0;
        for (int axis = 0; axis < 3; ++axis)
          product += CornerSide(a, axis) * CornerSide(b, axis) * w[axis];
        const size_t slot = neighbour_count * (size_t)c + NeighbourSlot(d[0], d[1], d[2]);
        couplings_[slot] += quarter_area * quarter_area * product;
        columns_[slot] = (PetscInt)grid.CellId(index[0] + d[0], index[1] + d[1], index[2] + d[2]);
      }
    }
  }
  PetscCall(VecRestoreArrayRead(local, &weight));
  PetscCall(VecGhostRestoreLocalForm(inverse_mass_, &local));

  // Natural cell ids of the neighbours to PETSc cell indices, through the rank of each existing
  // cell among the existing ones (an AO needs a permutation of 0..N-1; a shaped or masked lattice
  // leaves gaps in the box's cell ids).
  std::vector<PetscInt> compact(grid.BoxCellCount(), -1);
  PetscInt existing_cells = 0;
  for (GlobalId k = 0; k < grid.Cells()[2]; ++k)
    for (GlobalId j = 0; j < grid.Cells()[1]; ++j)
      for (GlobalId i = 0; i < grid.Cells()[0]; ++i)
        if (grid.CellExists(i, j, k)) compact[grid.CellId(i, j, k)] = existing_cells++;
  for (PetscInt &column : columns_)
    if (column >= 0) column = compact[column];
  std::vector<PetscInt> natural(cells), petsc(cells);
  for (PetscInt c = 0; c < cells; ++c)
    natural[c] = compact[lattice.CellIds()[c]], petsc[c] = first + c;
  AO ordering;
  PetscCall(AOCreateMemoryScalable(lattice.Comm(), cells, natural.data(), petsc.data(), &ordering));
  std::vector<PetscInt> existing;
  for (PetscInt column : columns_)
    if (column >= 0) existing.push_back(column);
  PetscCall(AOApplicationToPetsc(ordering, (PetscInt)existing.size(), existing.data()));
  PetscCall(AODestroy(&ordering));
  size_t next = 0;
  for (PetscInt &column : columns_)
    if (column >= 0) column = existing[next++];

  PetscCall(MatCreateAIJ(lattice.Comm(), cells, cells, PETSC_DETERMINE, PETSC_DETERMINE, neighbour_count,
                         nullptr, neighbour_count - 1, nullptr, &preconditioner_));
  PetscCall(MatSetOption(preconditioner_, MAT_SPD, PETSC_TRUE));
  PetscCall(MatSetOption(preconditioner_, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_TRUE));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// P = dt^2 G0 W G0^T + 1/s, own rows only (no entries travel between ranks).
PetscErrorCode VolumePressure::AssemblePreconditioner() {
  const PetscInt cells = system_->Lattice().LocalCellCount();
  PetscInt first;
  PetscFunctionBeginUser;
  PetscCall(VecGetOwnershipRange(pressure_, &first, nullptr));
  for (PetscInt c = 0; c < cells; ++c) {
    PetscInt row = first + c, columns[neighbour_count];
    PetscScalar values[neighbour_count];
    int n = 0;
    for (int slot = 0; slot < neighbour_count; ++slot) {
      const size_t k = neighbour_count * (size_t)c + slot;
      if (columns_[k] < 0) continue;
      columns[n] = columns_[k];
      values[n] = step_ * step_ * couplings_[k] + (columns_[k] == row ? compliance_[c] : 0.0);
      ++n;
    }
    PetscCall(MatSetValues(preconditioner_, 1, &row, n, columns, values, INSERT_VALUES));
  }
  PetscCall(MatAssemblyBegin(preconditioner_, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(preconditioner_, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode VolumePressure::Rebuild() {
  PetscFunctionBeginUser;
  PetscCall(SetInverseMass());
  PetscCall(MatDestroy(&preconditioner_));
  PetscCall(BuildPattern());
  step_ = 0;
  PetscFunctionReturn(PETSC_SUCCESS);
}

namespace {

/// A new cell vector of `cells` local entries holding the entries of `vector` that `map` keeps.
PetscErrorCode KeptCellValues(Vec vector, const std::vector<PetscInt> &map, PetscInt cells, Vec *kept) {
  const PetscScalar *from;
  PetscScalar *to;
  MPI_Comm comm;
  PetscFunctionBeginUser;
  PetscCall(PetscObjectGetComm((PetscObject)vector, &comm));
  PetscCall(VecCreateMPI(comm, cells, PETSC_DETERMINE, kept));
  PetscCall(VecGetArrayRead(vector, &from));
  PetscCall(VecGetArray(*kept, &to));
  for (size_t c = 0; c < map.size(); ++c)
    if (map[c] >= 0) to[map[c]] = from[c];
  PetscCall(VecRestoreArray(*kept, &to));
  PetscCall(VecRestoreArrayRead(vector, &from));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace

PetscErrorCode VolumePressure::RemoveCells(const std::vector<PetscInt> &map) {
  const PetscInt cells = system_->Lattice().LocalCellCount();
  PetscFunctionBeginUser;
  for (Vec *vector : {&pressure_, &gradient_scale_}) {
    Vec kept;
    PetscCall(KeptCellValues(*vector, map, cells, &kept));
    PetscCall(VecDestroy(vector));
    *vector = kept;
  }
  PetscCall(VecDestroy(&scaled_residual_));
  PetscCall(VecDuplicate(pressure_, &scaled_residual_));
  size_t kept = 0;
  for (size_t c = 0; c < map.size(); ++c) {
    if (map[c] < 0) continue;
    compliance_[kept] = compliance_[c];
    std::copy_n(gradients_.begin() + 24 * c, 24, gradients_.begin() + 24 * kept);
    ++kept;
  }
  compliance_.resize(kept);
  gradients_.resize(24 * kept);
  PetscCall(KSPReset(solver_)); // P changes size
  PetscCall(Rebuild());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode VolumePressure::SetInverseMass() {
  PetscFunctionBeginUser;
  PetscCall(VecCopy(system_->LumpedMass(), inverse_mass_));
  PetscCall(VecReciprocal(inverse_mass_));
  PetscCall(system_->Conditions().SetConstrained(inverse_mass_, 0.0));
  PetscCall(VecGhostUpdateBegin(inverse_mass_, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecGhostUpdateEnd(inverse_mass_, INSERT_VALUES, SCATTER_FORWARD));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode VolumePressure::SetStep(double step) {
  PetscFunctionBeginUser;
  if (step == step_) PetscFunctionReturn(PETSC_SUCCESS);
  step_ = step;
  PetscCall(AssemblePreconditioner());
  PetscCall(KSPSetOperators(solver_, preconditioner_, preconditioner_));
  PetscCall(KSPSetUp(solver_));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode VolumePressure::SetFromPositions(Vec positions) {
  const ForceModel &model = system_->Model();
  const double rest = model.Geometry().rest_volume;
  PetscScalar *p;
  PetscFunctionBeginUser;
  PetscCall(VecGetArray(pressure_, &p));
  PetscCall(VisitCells(system_->Lattice(), positions, [&](PetscInt c, const ElementVectors &element) {
    p[c] = model.Constants(c).volume_energy_scale * (ElementVolume(element) - rest);
    return PETSC_SUCCESS;
  }));
  PetscCall(VecRestoreArray(pressure_, &p));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode VolumePressure::Residual(Vec positions, Vec residual) const {
  const double rest = system_->Model().Geometry().rest_volume;
  const PetscScalar *p;
  PetscScalar *r;
  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(pressure_, &p));
  PetscCall(VecGetArray(residual, &r));
  PetscCall(VisitCells(system_->Lattice(), positions, [&](PetscInt c, const ElementVectors &element) {
    r[c] = ElementVolume(element) - rest - compliance_[c] * p[c];
    return PETSC_SUCCESS;
  }));
  PetscCall(VecRestoreArray(residual, &r));
  PetscCall(VecRestoreArrayRead(pressure_, &p));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode VolumePressure::Solve(Vec residual, Vec correction) {
  PetscFunctionBeginUser;
  PetscCall(VecPointwiseMult(scaled_residual_, residual, gradient_scale_));
  PetscCall(KSPSolve(solver_, scaled_residual_, correction));
  PetscCall(VecPointwiseMult(correction, correction, gradient_scale_));
  KSPConvergedReason reason;
  PetscCall(KSPGetConvergedReason(solver_, &reason));
  PetscCheck(
      reason >= 0, system_->Lattice().Comm(), PETSC_ERR_NOT_CONVERGED,
      "the pressure solve of ts_type implicit_volume failed (%s): check the pressure_ksp_/pressure_pc_ "
      "options",
      KSPConvergedReasons[reason]);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode VolumePressure::SetGradients(Vec positions) {
  const double spacing = system_->Lattice().GetLattice().Spacing();
  const double rest_norm = std::sqrt(1.5) * spacing * spacing; // |G0| of a rest cube: 24 entries of h^2 / 4
  PetscScalar *scale;
  PetscFunctionBeginUser;
  PetscCall(VecGetArray(gradient_scale_, &scale));
  PetscCall(VisitCells(system_->Lattice(), positions, [&](PetscInt c, const ElementVectors &element) {
    const ElementVectors gradient = ElementVolumeGradient(AveragedEdgeVectors(element));
    std::copy(gradient.data(), gradient.data() + 24, gradients_.data() + 24 * (size_t)c);
    scale[c] = rest_norm / std::max(gradient.norm(), 1e-3 * rest_norm);
    return PETSC_SUCCESS;
  }));
  PetscCall(VecRestoreArray(gradient_scale_, &scale));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode VolumePressure::Displace(Vec correction, Vec positions, Vec work) const {
  const DistributedLattice &lattice = system_->Lattice();
  Vec local;
  const PetscScalar *dp, *weight;
  PetscScalar *w, *y;
  PetscFunctionBeginUser;
  PetscCall(VecGhostGetLocalForm(work, &local));
  PetscCall(VecSet(local, 0.0));
  PetscCall(VecGetArray(local, &w));
  PetscCall(VecGetArrayRead(correction, &dp));
  const PetscInt *corners = lattice.Corners().data();
  for (PetscInt c = 0; c < lattice.LocalCellCount(); ++c) {
    const double *g = gradients_.data() + 24 * (size_t)c;
    for (int a = 0; a < corner_count; ++a)
      for (int d = 0; d < 3; ++d)
        w[3 * corners[8 * c + a] + d] += dp[c] * g[3 * a + d];
  }
  PetscCall(VecRestoreArrayRead(correction, &dp));
  PetscCall(VecRestoreArray(local, &w));
  PetscCall(VecGhostRestoreLocalForm(work, &local));
  PetscCall(VecGhostUpdateBegin(work, ADD_VALUES, SCATTER_REVERSE));
  PetscCall(VecGhostUpdateEnd(work, ADD_VALUES, SCATTER_REVERSE));
  PetscCall(VecGetArrayRead(work, &dp));
  PetscCall(VecGetArrayRead(inverse_mass_, &weight));
  PetscCall(VecGetArray(positions, &y));
  const double factor = step_ * step_;
  for (PetscInt q = 0; q < 3 * lattice.OwnedCount(); ++q)
    y[q] -= factor * weight[q] * dp[q];
  PetscCall(VecRestoreArray(positions, &y));
  PetscCall(VecRestoreArrayRead(inverse_mass_, &weight));
  PetscCall(VecRestoreArrayRead(work, &dp));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode VolumePressure::ToParticleVector(Vec particles) const {
  const DistributedLattice &lattice = system_->Lattice();
  Vec local;
  const PetscScalar *p;
  PetscScalar *values;
  PetscFunctionBeginUser;
  PetscCall(VecGhostGetLocalForm(particles, &local));
  PetscCall(VecSet(local, 0.0));
  PetscCall(VecGetArray(local, &values));
  PetscCall(VecGetArrayRead(pressure_, &p));
  for (PetscInt c = 0; c < lattice.LocalCellCount(); ++c)
    values[3 * lattice.Corners()[8 * c]] = p[c];
  PetscCall(VecRestoreArrayRead(pressure_, &p));
  PetscCall(VecRestoreArray(local, &values));
  PetscCall(VecGhostRestoreLocalForm(particles, &local));
  PetscCall(VecGhostUpdateBegin(particles, ADD_VALUES, SCATTER_REVERSE));
  PetscCall(VecGhostUpdateEnd(particles, ADD_VALUES, SCATTER_REVERSE));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode VolumePressure::FromParticleVector(Vec particles) {
  const DistributedLattice &lattice = system_->Lattice();
  Vec local;
  const PetscScalar *values;
  PetscScalar *p;
  PetscFunctionBeginUser;
  PetscCall(VecGhostUpdateBegin(particles, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecGhostUpdateEnd(particles, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecGhostGetLocalForm(particles, &local));
  PetscCall(VecGetArrayRead(local, &values));
  PetscCall(VecGetArray(pressure_, &p));
  for (PetscInt c = 0; c < lattice.LocalCellCount(); ++c)
    p[c] = values[3 * lattice.Corners()[8 * c]];
  PetscCall(VecRestoreArray(pressure_, &p));
  PetscCall(VecRestoreArrayRead(local, &values));
  PetscCall(VecGhostRestoreLocalForm(particles, &local));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
