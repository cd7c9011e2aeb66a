// The assembled stiffness (Hessian of the potential energy) of the force model.
#include "simulation/force_model.hpp"

#include "partition/assembly_rounds.hpp"
#include "simulation/cell_visitor.hpp"
#include "model/element_topology.hpp"
#include "model/gravity_element.hpp"
#include "model/spring_element.hpp"
#include "model/volume_element.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <vector>

namespace mss {

PetscErrorCode ForceModel::CreateStiffnessMatrix(Mat *stiffness) const {
  PetscFunctionBeginUser;
  const PetscInt local_rows = 3 * lattice_->OwnedCount();
  Mat preallocator;
  PetscCall(MatCreate(lattice_->Comm(), &preallocator));
  PetscCall(MatSetType(preallocator, MATPREALLOCATOR));
  PetscCall(MatSetSizes(preallocator, local_rows, local_rows, PETSC_DETERMINE, PETSC_DETERMINE));
  PetscCall(MatSetBlockSize(preallocator, 3));
  if (!local_to_global_) { // only runs that assemble matrices need it
    const std::vector<PetscInt> blocks = lattice_->LocalToGlobalBlocks();
    PetscCall(ISLocalToGlobalMappingCreate(lattice_->Comm(), 3, (PetscInt)blocks.size(), blocks.data(),
                                           PETSC_COPY_VALUES, &local_to_global_));
  }
  PetscCall(MatSetLocalToGlobalMapping(preallocator, local_to_global_, local_to_global_));
  PetscCall(MatSetUp(preallocator));
  const PetscInt *corners = lattice_->Corners().data();
  const ElementHessian zero = ElementHessian::Zero();
  for (PetscInt c = 0; c < lattice_->LocalCellCount(); ++c)
    PetscCall(MatSetValuesBlockedLocal(preallocator, 8, corners + 8 * c, 8, corners + 8 * c, zero.data(),
                                       ADD_VALUES));
  for (PetscInt p = 0; p < lattice_->OwnedCount(); ++p) // free slots: the constraints' diagonal
    if (!lattice_->SlotUsed(p))
      PetscCall(MatSetValuesBlockedLocal(preallocator, 1, &p, 1, &p, zero.data(), ADD_VALUES));
  PetscCall(MatAssemblyBegin(preallocator, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(preallocator, MAT_FINAL_ASSEMBLY));

  PetscCall(MatCreate(lattice_->Comm(), stiffness));
  PetscCall(MatSetSizes(*stiffness, local_rows, local_rows, PETSC_DETERMINE, PETSC_DETERMINE));
  PetscCall(MatSetBlockSize(*stiffness, 3));
  PetscCall(MatSetType(*stiffness, MATAIJ));
  PetscCall(MatSetOptionsPrefix(*stiffness, "stiffness_"));
  PetscCall(MatSetFromOptions(*stiffness));
  PetscCall(MatSetLocalToGlobalMapping(*stiffness, local_to_global_, local_to_global_));
  PetscCall(MatPreallocatorPreallocate(preallocator, PETSC_TRUE, *stiffness));
  PetscCall(MatDestroy(&preallocator));
  PetscCall(MatSetOption(*stiffness, MAT_SYMMETRIC, PETSC_TRUE));
  PetscCall(MatSetOption(*stiffness, MAT_SYMMETRY_ETERNAL, PETSC_TRUE));
  PetscCall(MatSetOption(*stiffness, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_TRUE));

  MatNullSpace rigid_body;
  Vec coordinates;
  PetscCall(VecDuplicate(reference_, &coordinates));
  PetscCall(VecCopy(reference_, coordinates));
  PetscCall(MatNullSpaceCreateRigidBody(coordinates, &rigid_body));
  PetscCall(MatSetNearNullSpace(*stiffness, rigid_body));
  PetscCall(MatNullSpaceDestroy(&rigid_body));
  PetscCall(VecDestroy(&coordinates));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ForceModel::AssembleStiffness(Vec positions, Mat stiffness) const {
  Vec position_local;
  const PetscScalar *x;
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(GetModelEvents().jacobian, 0, 0, 0, 0));
  if (assembly_rounds_.particle_round.empty()) PetscCall(ComputeAssemblyRounds(*lattice_, assembly_rounds_));
  PetscCall(MatZeroEntries(stiffness));
  PetscCall(ExchangeGhostPositions(positions));
  PetscCall(VecGhostGetLocalForm(positions, &position_local));
  PetscCall(VecGetArrayRead(position_local, &x));
  // Round 0: every cell's rows of owned corners; round r: the rows of the owners this rank sends
  // to r-th (partition/assembly_rounds.hpp), each round ended by a flush, so that off-process
  // contributions are summed in the same order in every run.
  for (PetscInt round = 0; round <= assembly_rounds_.rounds; ++round) {
    PetscCall(AddCellHessians(x, assembly_rounds_.cells[round], round, stiffness));
    if (round < assembly_rounds_.rounds) {
      PetscCall(MatAssemblyBegin(stiffness, MAT_FLUSH_ASSEMBLY));
      PetscCall(MatAssemblyEnd(stiffness, MAT_FLUSH_ASSEMBLY));
    }
  }
  PetscCall(VecRestoreArrayRead(position_local, &x));
  PetscCall(VecGhostRestoreLocalForm(positions, &position_local));
  PetscCall(MatAssemblyBegin(stiffness, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(stiffness, MAT_FINAL_ASSEMBLY));
  PetscCall(PetscLogEventEnd(GetModelEvents().jacobian, 0, 0, 0, 0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ForceModel::AddCellHessians(const PetscScalar *x, const std::vector<PetscInt> &cells,
                                           PetscInt round, Mat stiffness) const {
  const PetscInt *corners = lattice_->Corners().data();
  const std::vector<PetscInt> &particle_round = assembly_rounds_.particle_round;
  ElementVectors element;
  ElementHessian hessian;
  std::array<PetscInt, corner_count> rows;
  std::array<double, 24 * 24> values;
  PetscFunctionBeginUser;
  for (const PetscInt c : cells) {
    const PetscInt *cell = corners + 8 * c;
    int count = 0;
    for (int a = 0; a < corner_count; ++a)
      if (particle_round[cell[a]] == round) rows[count++] = a;
    if (count == 0) continue;
    GatherCorners(x, cell, element);
    hessian.setZero();
    const ElementConstants &constants = Constants(c);
    AddSpringElementHessian(constants, element, hessian, positive_semidefinite_);
    if (constants.has_volume_correction)
      AddVolumeElementHessian(constants, element, hessian, positive_semidefinite_);
    // The element Hessian is symmetric, so its column-major storage is also row-major: the 3 rows
    // of corner a are the 72 values from 72 a on.
    const double *selected = hessian.data();
    if (count < corner_count) {
      for (int n = 0; n < count; ++n)
        std::copy(hessian.data() + 72 * rows[n], hessian.data() + 72 * (rows[n] + 1), values.data() + 72 * n);
      selected = values.data();
    }
    PetscInt row_particles[corner_count];
    for (int n = 0; n < count; ++n)
      row_particles[n] = cell[rows[n]];
    PetscCall(MatSetValuesBlockedLocal(stiffness, count, row_particles, 8, cell, selected, ADD_VALUES));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
