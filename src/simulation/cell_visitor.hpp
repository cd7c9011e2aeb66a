// Internal to the force model's files: the loop over the local cells of the distributed lattice
// with their corner positions (ghosts updated first).
#pragma once

#include "model/element_topology.hpp"
#include "model/element_types.hpp"
#include "simulation/force_model.hpp"

namespace mss {

// Gathers the 8 corner positions of local cell c from a local (ghosted) array.
inline void GatherCorners(const PetscScalar *local, const PetscInt *corners, ElementVectors &element) {
  for (int a = 0; a < corner_count; ++a)
    element.col(a) = Eigen::Map<const Eigen::Vector3d>(local + 3 * corners[a]);
}
// Brings the positions of ghost particles from their owners.
inline PetscErrorCode ExchangeGhostPositions(Vec positions) {
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(GetModelEvents().ghost_exchange, 0, 0, 0, 0));
  PetscCall(VecGhostUpdateBegin(positions, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecGhostUpdateEnd(positions, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(PetscLogEventEnd(GetModelEvents().ghost_exchange, 0, 0, 0, 0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Updates the ghost positions, then calls visit(c, element) with the corner positions of every
// local cell c.
template <typename Visitor>
PetscErrorCode VisitCells(const DistributedLattice &lattice, Vec positions, Visitor &&visit) {
  Vec position_local;
  const PetscScalar *x;
  PetscFunctionBeginUser;
  PetscCall(ExchangeGhostPositions(positions));
  PetscCall(VecGhostGetLocalForm(positions, &position_local));
  PetscCall(VecGetArrayRead(position_local, &x));
  const PetscInt *corners = lattice.Corners().data();
  ElementVectors element;
  for (PetscInt c = 0; c < lattice.LocalCellCount(); ++c) {
    GatherCorners(x, corners + 8 * c, element);
    PetscCall(visit(c, element));
  }
  PetscCall(VecRestoreArrayRead(position_local, &x));
  PetscCall(VecGhostRestoreLocalForm(positions, &position_local));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
