// The mechanical system: forces, Newton matrices and measures shared by every solver.
#include "simulation/mechanical_system.hpp"

#include <algorithm>
#include <limits>

namespace mss {

MechanicalSystem::~MechanicalSystem() {
  MatDestroy(&reference_stiffness_);
  VecDestroy(&damping_work_);
}

PetscErrorCode MechanicalSystem::Setup(const DistributedLattice &lattice, const Scene &scene,
                                       const std::vector<Material> &materials,
                                       const ClassificationReuse &reuse) {
  PetscFunctionBeginUser;
  model_.KeepClassification(scene.ChangesTopology()); // for the set-up after a change
  PetscCall(model_.Setup(lattice, materials, scene.gravity, reuse));
  PetscCall(conditions_.Setup(lattice, scene, model_.ReferencePositions()));
  // scales of the stiffest material: the constraint rows' and the contact penalty (penetration
  // h / 10 under a contact pressure E / (1 - nu^2))
  double plane_modulus = 0;
  constraint_scale_ = 0;
  for (size_t n = 0; n < materials.size(); ++n) {
    constraint_scale_ = std::max(constraint_scale_, 4.0 * model_.MaterialConstants()[n].edge_stiffness);
    const Material &material = materials[n];
    plane_modulus = std::max(plane_modulus,
                             material.young_modulus / (1 - material.poisson_ratio * material.poisson_ratio));
  }
  const double contact_stiffness = 10.0 * plane_modulus * lattice.GetLattice().Spacing();
  // a change in place may leave a particle with one cell: the contact's stable step allows for it
  double lightest_new_particle = std::numeric_limits<double>::infinity();
  if (scene.ChangesTopology())
    for (const ElementConstants &constants : model_.MaterialConstants())
      lightest_new_particle = std::min(lightest_new_particle, constants.corner_mass);
  PetscCall(tools_.Setup(lattice, scene, model_.LumpedMass(), contact_stiffness,
                         scene.tools.empty() ? std::vector<PetscInt>{} : model_.NonInteriorCells(),
                         lightest_new_particle));
  if (scene.problem == ProblemKind::dynamic) {
    damping_mass_ = scene.damping_mass;
    damping_stiffness_ = scene.damping_stiffness;
  }
  PetscCall(AssembleReferenceStiffness());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode MechanicalSystem::AssembleReferenceStiffness() {
  PetscFunctionBeginUser;
  PetscCall(MatDestroy(&reference_stiffness_));
  if (damping_stiffness_ > 0) {
    PetscCall(model_.CreateStiffnessMatrix(&reference_stiffness_));
    PetscCall(model_.AssembleStiffness(model_.ReferencePositions(), reference_stiffness_));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode MechanicalSystem::ApplySeparation(const DistributedLattice::SeparationUpdate &update) {
  PetscFunctionBeginUser;
  PetscCall(model_.ApplySeparation(update));
  std::vector<PetscInt> slots;
  for (const auto &copy : update.copies)
    slots.push_back(copy[0]);
  PetscCall(conditions_.AddParticles(slots));
  PetscCall(AssembleReferenceStiffness()); // stiffness damping: K0 on the changed pattern
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode MechanicalSystem::ApplyRemoval(const DistributedLattice::RemovalUpdate &update) {
  PetscFunctionBeginUser;
  PetscCall(model_.ApplyRemoval(update));
  std::vector<PetscInt> added, owned; // new split particles (in new slots), dropped owned ones
  for (const auto &copy : update.copies)
    if (Lattice().ParticleIds()[copy[0]] >= Lattice().GetLattice().GridPointCount()) added.push_back(copy[0]);
  PetscCall(conditions_.AddParticles(added));
  for (PetscInt p : update.dropped)
    if (p < Lattice().OwnedCount()) owned.push_back(p);
  PetscCall(conditions_.DropParticles(owned));
  PetscCall(AssembleReferenceStiffness());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode MechanicalSystem::ChangeContactSurface(const std::vector<std::array<PetscInt, 2>> &copies) {
  PetscFunctionBeginUser;
  if (!tools_.Empty())
    PetscCall(tools_.ChangeSurface(model_.LumpedMass(), model_.NonInteriorCells(), copies));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode MechanicalSystem::ComputeForces(Vec positions, Vec velocity, Vec forces, ModelEnergy *energy,
                                               const double *cell_pressure) const {
  PetscFunctionBeginUser;
  PetscCall(model_.ComputeForces(positions, forces, energy, cell_pressure));
  if (!tools_.Empty()) PetscCall(tools_.AddForces(positions, forces));
  if (velocity) PetscCall(AddDampingForces(velocity, forces));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode MechanicalSystem::DampingWork(Vec *work) const {
  PetscFunctionBeginUser;
  if (!damping_work_) PetscCall(VecDuplicate(model_.LumpedMass(), &damping_work_));
  *work = damping_work_;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode MechanicalSystem::AddDampingForces(Vec velocity, Vec forces) const {
  PetscFunctionBeginUser;
  if (damping_mass_ > 0) {
    Vec momentum = nullptr;
    PetscCall(DampingWork(&momentum));
    PetscCall(VecPointwiseMult(momentum, model_.LumpedMass(), velocity));
    PetscCall(VecAXPY(forces, -damping_mass_, momentum));
  }
  PetscCall(AddStiffnessDampingForces(velocity, forces));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode MechanicalSystem::AddStiffnessDampingForces(Vec velocity, Vec forces) const {
  PetscFunctionBeginUser;
  if (reference_stiffness_) {
    Vec product = nullptr;
    PetscCall(DampingWork(&product));
    PetscCall(MatMult(reference_stiffness_, velocity, product));
    PetscCall(VecAXPY(forces, -damping_stiffness_, product));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode MechanicalSystem::ComputeAcceleration(Vec positions, Vec velocity, Vec forces,
                                                     Vec acceleration) const {
  PetscFunctionBeginUser;
  PetscCall(ComputeForces(positions, velocity, forces));
  PetscCall(VecPointwiseDivide(acceleration, forces, model_.LumpedMass()));
  PetscCall(conditions_.SetConstrained(acceleration, 0.0));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode MechanicalSystem::ApplyMassAndDamping(double mass_shift, Vec v, Vec y, Vec work) const {
  PetscFunctionBeginUser;
  PetscCall(VecPointwiseMult(y, model_.LumpedMass(), v));
  PetscCall(VecScale(y, mass_shift + damping_mass_));
  if (reference_stiffness_) {
    PetscCall(MatMult(reference_stiffness_, v, work));
    PetscCall(VecAXPY(y, damping_stiffness_, work));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode MechanicalSystem::AssembleStiffness(Vec positions, Mat matrix) const {
  PetscFunctionBeginUser;
  PetscCall(model_.AssembleStiffness(positions, matrix));
  if (!tools_.Empty()) PetscCall(tools_.AddStiffness(positions, matrix, symmetric_matrix_));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode MechanicalSystem::AssembleNewtonMatrix(Vec positions, double mass_shift, double damping_shift,
                                                      Mat matrix) const {
  PetscFunctionBeginUser;
  PetscCall(AssembleStiffness(positions, matrix));
  PetscCall(AddMassAndDamping(mass_shift, damping_shift, matrix));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode MechanicalSystem::AddMassAndDamping(double mass_shift, double damping_shift,
                                                   Mat matrix) const {
  PetscFunctionBeginUser;
  if (reference_stiffness_ && damping_shift != 0)
    PetscCall(
        MatAXPY(matrix, damping_shift * damping_stiffness_, reference_stiffness_, SAME_NONZERO_PATTERN));
  const double diagonal_scale = mass_shift + damping_shift * damping_mass_;
  if (diagonal_scale != 0) {
    Vec diagonal;
    PetscCall(VecDuplicate(model_.LumpedMass(), &diagonal));
    PetscCall(VecCopy(model_.LumpedMass(), diagonal));
    PetscCall(VecScale(diagonal, diagonal_scale));
    PetscCall(MatDiagonalSet(matrix, diagonal, ADD_VALUES));
    PetscCall(VecDestroy(&diagonal));
  }
  PetscCall(ConstrainMatrix(matrix));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode MechanicalSystem::ConstrainMatrix(Mat matrix) const {
  PetscFunctionBeginUser;
  const std::vector<PetscInt> &rows = conditions_.ConstrainedRows();
  PetscCall(
      MatZeroRowsColumns(matrix, (PetscInt)rows.size(), rows.data(), constraint_scale_, nullptr, nullptr));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode MechanicalSystem::KineticEnergy(Vec velocity, double *kinetic) const {
  PetscFunctionBeginUser;
  Vec momentum;
  PetscCall(VecDuplicate(velocity, &momentum));
  PetscCall(VecPointwiseMult(momentum, model_.LumpedMass(), velocity));
  PetscScalar twice_kinetic;
  PetscCall(VecDot(momentum, velocity, &twice_kinetic));
  PetscCall(VecDestroy(&momentum));
  *kinetic = 0.5 * twice_kinetic;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode MechanicalSystem::Measure(Vec positions, Vec velocity, Vec forces,
                                         SystemMeasure &measure) const {
  PetscFunctionBeginUser;
  PetscCall(model_.ComputeForces(positions, forces, &measure.energy));
  PetscCall(conditions_.Measure(positions, forces, measure.faces));
  PetscCall(model_.ComputeVolumeStatistics(positions, measure.volume));
  measure.kinetic = 0;
  if (velocity) PetscCall(KineticEnergy(velocity, &measure.kinetic));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
