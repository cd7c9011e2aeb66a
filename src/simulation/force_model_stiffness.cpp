// The assembled stiffness (Hessian of the potential energy) of the force model.
#include "simulation/force_model.hpp"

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
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(GetModelEvents().jacobian, 0, 0, 0, 0));
  PetscCall(MatZeroEntries(stiffness));
  const PetscInt *corners = lattice_->Corners().data();
  ElementHessian hessian;
  PetscCall(
      VisitCells(*lattice_, positions, [&](PetscInt c, const ElementVectors &element) -> PetscErrorCode {
        PetscFunctionBeginUser;
        hessian.setZero();
        AddSpringElementHessian(constants_, element, hessian, positive_semidefinite_);
        if (constants_.has_volume_correction)
          AddVolumeElementHessian(constants_, element, hessian, positive_semidefinite_);
        // The element Hessian is symmetric, so its column-major storage is also row-major.
        PetscCall(MatSetValuesBlockedLocal(stiffness, 8, corners + 8 * c, 8, corners + 8 * c, hessian.data(),
                                           ADD_VALUES));
        PetscFunctionReturn(PETSC_SUCCESS);
      }));
  PetscCall(MatAssemblyBegin(stiffness, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(stiffness, MAT_FINAL_ASSEMBLY));
  PetscCall(PetscLogEventEnd(GetModelEvents().jacobian, 0, 0, 0, 0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
