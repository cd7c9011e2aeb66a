// Volume statistics and per-cell output fields of the force model.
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

PetscErrorCode ForceModel::ComputeCellFields(Vec positions, std::vector<double> &volume_ratio,
                                             std::vector<double> &spring_strain) const {
  return CellFields(positions, true, volume_ratio, spring_strain);
}

PetscErrorCode ForceModel::CellFields(Vec positions, bool with_strain, std::vector<double> &volume_ratio,
                                      std::vector<double> &spring_strain) const {
  PetscFunctionBeginUser;
  volume_ratio.resize(lattice_->LocalCellCount());
  spring_strain.assign(lattice_->LocalCellCount(), 0.0);
  PetscCall(VisitCells(*lattice_, positions, [&](PetscInt c, const ElementVectors &element) {
    volume_ratio[c] = ElementVolume(element) / Geometry().rest_volume;
    if (!with_strain) return PETSC_SUCCESS;
    double strain = 0;
    for (const ElementSpring &spring : element_springs) {
      const double rest = spring.kind == SpringKind::edge            ? Geometry().edge_length
                          : spring.kind == SpringKind::face_diagonal ? Geometry().face_length
                                                                     : Geometry().inner_length;
      strain = std::max(
          strain, std::abs((element.col(spring.second) - element.col(spring.first)).norm() / rest - 1.0));
    }
    spring_strain[c] = strain;
    return PETSC_SUCCESS;
  }));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ForceModel::ComputeVolumeStatistics(Vec positions, VolumeStatistics &statistics,
                                                   bool with_spring_strain) const {
  std::vector<double> volume_ratio, spring_strain;
  PetscFunctionBeginUser;
  PetscCall(CellFields(positions, with_spring_strain, volume_ratio, spring_strain));
  double local_total = 0, local_strain = 0;
  const size_t materials = materials_.size();
  std::vector<double> material_total(materials, 0.0), material_minimum(materials, 1e300);
  struct {
    double value;
    int rank;
  } local_minimum = {1e300, 0}, global_minimum;
  PetscInt minimum_cell = -1;
  for (size_t c = 0; c < volume_ratio.size(); ++c) {
    local_total += volume_ratio[c] * Geometry().rest_volume;
    local_strain = std::max(local_strain, spring_strain[c]);
    material_total[cell_materials_[c]] += volume_ratio[c] * Geometry().rest_volume;
    const double &ratio = volume_ratio[c];
    double &material_minimum_ratio = material_minimum[cell_materials_[c]];
    if (!(ratio >= material_minimum_ratio)) material_minimum_ratio = std::isnan(ratio) ? -1e300 : ratio;
    // NaN compares false: make it the minimum so that a blow-up is reported at its cell.
    if (!(volume_ratio[c] >= local_minimum.value))
      local_minimum.value = volume_ratio[c], minimum_cell = (PetscInt)c;
  }
  if (minimum_cell >= 0 && std::isnan(local_minimum.value)) local_minimum.value = -1e300;
  PetscCallMPI(MPI_Comm_rank(lattice_->Comm(), &local_minimum.rank));
  PetscCallMPI(
      MPI_Allreduce(&local_minimum, &global_minimum, 1, MPI_DOUBLE_INT, MPI_MINLOC, lattice_->Comm()));
  GlobalId cell = minimum_cell >= 0 ? lattice_->CellIds()[minimum_cell] : -1;
  PetscCallMPI(MPI_Bcast(&cell, 1, MPI_INT64_T, global_minimum.rank, lattice_->Comm()));
  PetscCallMPI(MPI_Allreduce(&local_total, &statistics.total, 1, MPI_DOUBLE, MPI_SUM, lattice_->Comm()));
  PetscCallMPI(MPI_Allreduce(&local_strain, &statistics.maximum_spring_strain, 1, MPI_DOUBLE, MPI_MAX,
                             lattice_->Comm()));
  statistics.material_total.assign(materials, 0.0);
  statistics.material_minimum_ratio.assign(materials, 0.0);
  PetscCallMPI(MPI_Allreduce(material_total.data(), statistics.material_total.data(), (int)materials,
                             MPI_DOUBLE, MPI_SUM, lattice_->Comm()));
  PetscCallMPI(MPI_Allreduce(material_minimum.data(), statistics.material_minimum_ratio.data(),
                             (int)materials, MPI_DOUBLE, MPI_MIN, lattice_->Comm()));
  statistics.minimum_ratio = global_minimum.value;
  statistics.minimum_cell = cell;
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
