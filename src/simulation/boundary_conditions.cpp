// Face constraints of the bounding box and their measures.
#include "simulation/boundary_conditions.hpp"

#include <algorithm>
#include <iterator>
#include <map>

namespace mss {

PetscErrorCode BoundaryConditions::Setup(const DistributedLattice &lattice, const Scene &scene,
                                         Vec reference) {
  PetscFunctionBeginUser;
  lattice_ = &lattice;
  reference_ = reference;
  for (int face = 0; face < face_count; ++face) {
    faces_[face] = scene.faces[face];
    face_particles_[face].clear();
  }
  constraints_.clear();
  const PetscScalar *x0;
  PetscCall(VecGetArrayRead(reference, &x0));
  free_begin_ = free_end_ = lattice.OwnedCount();
  for (PetscInt p = 0; p < lattice.OwnedCount(); ++p)
    if (lattice.SlotUsed(p))
      AddParticle(p, lattice.GetLattice().ParticleIndex(lattice.ParticleIds()[p]), x0);
    else
      free_begin_ = std::min(free_begin_, p);
  PetscCall(VecRestoreArrayRead(reference, &x0));
  ListRows();
  GlobalId local_count = constraints_.size();
  PetscCallMPI(MPI_Allreduce(&local_count, &global_count_, 1, MPI_INT64_T, MPI_SUM, lattice.Comm()));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Where two faces constrain the same coordinate (an edge), the later face wins.
void BoundaryConditions::AddParticle(PetscInt p, const std::array<GlobalId, 3> &index,
                                     const PetscScalar *reference) {
  const auto &cells = lattice_->GetLattice().Cells();
  std::map<PetscInt, Constraint> by_coordinate;
  for (int face = 0; face < face_count; ++face) {
    const int axis = FaceAxis(face);
    if (index[axis] != (FaceIsHigh(face) ? cells[axis] : 0)) continue;
    face_particles_[face].push_back(p);
    const FaceCondition &condition = faces_[face];
    if (condition.kind == FaceKind::free) continue;
    for (int d = 0; d < 3; ++d) {
      if (condition.kind == FaceKind::roller && d != axis) continue;
      const PetscInt local = 3 * p + d;
      by_coordinate[local] = {local, face, reference[local], condition.displacement[d], condition.ramp};
    }
  }
  for (const auto &entry : by_coordinate)
    constraints_.push_back(entry.second);
}

void BoundaryConditions::ListRows() const {
  rows_stale_ = false;
  rows_.clear();
  const PetscInt first = 3 * lattice_->OwnedOffset();
  for (const Constraint &c : constraints_)
    rows_.push_back(first + c.local);
  ForEachHeldCoordinate([&](PetscInt q) { rows_.push_back(first + q); });
  if (!dropped_.empty()) std::sort(rows_.begin(), rows_.end());
}

PetscErrorCode BoundaryConditions::AddParticles(const std::vector<PetscInt> &slots) {
  PetscFunctionBeginUser;
  const PetscScalar *x0;
  PetscCall(VecGetArrayRead(reference_, &x0));
  for (PetscInt p : slots) {
    PetscCheck(p == free_begin_, PETSC_COMM_SELF, PETSC_ERR_PLIB,
               "a new particle must take the first free slot");
    ++free_begin_;
    AddParticle(p, lattice_->GetLattice().ParticleIndex(lattice_->ParticleIds()[p]), x0);
  }
  PetscCall(VecRestoreArrayRead(reference_, &x0));
  rows_stale_ = true;
  GlobalId local_count = constraints_.size();
  PetscCallMPI(MPI_Allreduce(&local_count, &global_count_, 1, MPI_INT64_T, MPI_SUM, lattice_->Comm()));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode BoundaryConditions::DropParticles(const std::vector<PetscInt> &slots) {
  PetscFunctionBeginUser;
  auto dropped = [&](PetscInt p) { return std::binary_search(slots.begin(), slots.end(), p); };
  constraints_.erase(std::remove_if(constraints_.begin(), constraints_.end(),
                                    [&](const Constraint &c) { return dropped(c.local / 3); }),
                     constraints_.end());
  for (std::vector<PetscInt> &particles : face_particles_)
    particles.erase(std::remove_if(particles.begin(), particles.end(), dropped), particles.end());
  std::vector<PetscInt> held;
  std::set_union(dropped_.begin(), dropped_.end(), slots.begin(), slots.end(), std::back_inserter(held));
  dropped_.swap(held);
  rows_stale_ = true;
  GlobalId local_count = constraints_.size();
  PetscCallMPI(MPI_Allreduce(&local_count, &global_count_, 1, MPI_INT64_T, MPI_SUM, lattice_->Comm()));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode BoundaryConditions::SetPositions(Vec positions, double time, double load, bool statics) const {
  PetscScalar *x;
  PetscFunctionBeginUser;
  PetscCall(VecGetArray(positions, &x));
  for (const Constraint &c : constraints_)
    x[c.local] = c.reference + (statics ? load : RampFactor(c.ramp, time)) * c.displacement;
  ForEachHeldCoordinate([&](PetscInt q) { x[q] = 0; });
  PetscCall(VecRestoreArray(positions, &x));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode BoundaryConditions::SetConstraintResidual(Vec positions, double time, double load,
                                                         bool statics, double scale, Vec residual) const {
  const PetscScalar *x;
  PetscScalar *r;
  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(positions, &x));
  PetscCall(VecGetArray(residual, &r));
  for (const Constraint &c : constraints_)
    r[c.local] =
        scale * (x[c.local] - (c.reference + (statics ? load : RampFactor(c.ramp, time)) * c.displacement));
  ForEachHeldCoordinate([&](PetscInt q) { r[q] = scale * x[q]; });
  PetscCall(VecRestoreArray(residual, &r));
  PetscCall(VecRestoreArrayRead(positions, &x));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode BoundaryConditions::SetVelocities(Vec velocity, double time) const {
  PetscScalar *v;
  PetscFunctionBeginUser;
  PetscCall(VecGetArray(velocity, &v));
  for (const Constraint &c : constraints_)
    v[c.local] = RampRate(c.ramp, time) * c.displacement;
  ForEachHeldCoordinate([&](PetscInt q) { v[q] = 0; });
  PetscCall(VecRestoreArray(velocity, &v));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode BoundaryConditions::SetConstrained(Vec vector, double value) const {
  PetscScalar *v;
  PetscFunctionBeginUser;
  PetscCall(VecGetArray(vector, &v));
  for (const Constraint &c : constraints_)
    v[c.local] = value;
  ForEachHeldCoordinate([&](PetscInt q) { v[q] = value; });
  PetscCall(VecRestoreArray(vector, &v));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode BoundaryConditions::CopyConstrained(Vec source, Vec vector) const {
  const PetscScalar *s;
  PetscScalar *v;
  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(source, &s));
  PetscCall(VecGetArray(vector, &v));
  for (const Constraint &c : constraints_)
    v[c.local] = s[c.local];
  ForEachHeldCoordinate([&](PetscInt q) { v[q] = s[q]; });
  PetscCall(VecRestoreArray(vector, &v));
  PetscCall(VecRestoreArrayRead(source, &s));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode BoundaryConditions::Measure(Vec positions, Vec forces,
                                           std::array<FaceMeasure, face_count> &faces) const {
  const PetscScalar *x, *f, *x0;
  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(positions, &x));
  PetscCall(VecGetArrayRead(forces, &f));
  PetscCall(VecGetArrayRead(reference_, &x0));
  // Per face: displacement sum (3), reaction (3), particle count, constrained count.
  std::vector<double> local(8 * face_count, 0.0), global(8 * face_count);
  for (int face = 0; face < face_count; ++face) {
    for (PetscInt p : face_particles_[face])
      for (int d = 0; d < 3; ++d)
        local[8 * face + d] += x[3 * p + d] - x0[3 * p + d];
    local[8 * face + 6] = (double)face_particles_[face].size();
  }
  for (const Constraint &c : constraints_) {
    local[8 * c.face + 3 + c.local % 3] -= f[c.local];
    local[8 * c.face + 7] += 1;
  }
  PetscCall(VecRestoreArrayRead(reference_, &x0));
  PetscCall(VecRestoreArrayRead(forces, &f));
  PetscCall(VecRestoreArrayRead(positions, &x));
  PetscCallMPI(
      MPI_Allreduce(local.data(), global.data(), (int)local.size(), MPI_DOUBLE, MPI_SUM, lattice_->Comm()));
  for (int face = 0; face < face_count; ++face) {
    const double *g = global.data() + 8 * face;
    FaceMeasure &m = faces[face];
    m.particles = (GlobalId)g[6];
    m.constrained = (GlobalId)g[7];
    m.mean_displacement =
        m.particles ? Eigen::Vector3d(Eigen::Vector3d(g[0], g[1], g[2]) / g[6]) : Eigen::Vector3d::Zero();
    m.reaction = Eigen::Vector3d(g[3], g[4], g[5]);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
