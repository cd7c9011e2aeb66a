// The mechanical system every solver works on: the force model (springs, volume correction,
// gravity), the boundary conditions, the lumped mass, the Rayleigh damping C = a M + b K0 and the
// contact with the scene's rigid tools (contact/tool_contact.hpp). It
// offers what the static and dynamic solvers need, each formula once:
//   - forces F(x) - C v, and the acceleration M^-1 (F - C v) with constrained rows zero;
//   - the Newton matrix K(x) + mass_shift M + damping_shift C, constrained rows and columns
//     replaced by the constraint scale on the diagonal (symmetric, as CG needs, unless a direct
//     solver takes the unsymmetric part of sliding friction);
//   - energies and the measured quantities (volume, faces' reactions and displacements).
// A new force term is one more term here, seen by every solver. The tools are placed by
// MoveTools (dynamic, at the time of the next evaluations) or SetLoad (static).
#pragma once

#include "contact/tool_contact.hpp"
#include "io/scene.hpp"
#include "simulation/boundary_conditions.hpp"
#include "simulation/force_model.hpp"

#include <array>

namespace mss {

/// What is measured of a state: volumes, energies, faces.
struct SystemMeasure {
  VolumeStatistics volume;
  ModelEnergy energy;
  double kinetic = 0; ///< 0 without a velocity
  std::array<FaceMeasure, face_count> faces;
};

class MechanicalSystem {
public:
  MechanicalSystem() = default;
  MechanicalSystem(const MechanicalSystem &) = delete;
  MechanicalSystem &operator=(const MechanicalSystem &) = delete;
  ~MechanicalSystem();

  /// Builds the model and the boundary conditions of the scene on the lattice (which must outlive
  /// the system); the reference stiffness K0 only when the scene has stiffness damping.
  /// materials: one per label of the lattice (ResolveLabelMaterials).
  /// reuse: after a topology change, what the model may take from the system before it.
  PetscErrorCode Setup(const DistributedLattice &lattice, const Scene &scene,
                       const std::vector<Material> &materials, const ClassificationReuse &reuse = {});

  ForceModel &Model() { return model_; }
  const ForceModel &Model() const { return model_; }
  const BoundaryConditions &Conditions() const { return conditions_; }
  const DistributedLattice &Lattice() const { return model_.Lattice(); }
  Vec LumpedMass() const { return model_.LumpedMass(); }
  /// The diagonal value of constrained rows: 4 ke, a typical stiffness.
  double ConstraintScale() const { return constraint_scale_; }
  bool HasDamping() const { return damping_mass_ != 0 || damping_stiffness_ != 0; }
  /// Whether Rayleigh damping's stiffness part is on (a matrix assembled at the rest positions).
  bool HasStiffnessDamping() const { return damping_stiffness_ != 0; }
  /// After an in-place separation of the lattice (DistributedLattice::ApplySeparation): the
  /// model's batches, masses and reference positions and the boundary conditions where it reached.
  PetscErrorCode ApplySeparation(const DistributedLattice::SeparationUpdate &update);
  /// After an in-place removal (DistributedLattice::ApplyRemoval): the model and the conditions.
  /// Collective.
  PetscErrorCode ApplyRemoval(const DistributedLattice::RemovalUpdate &update);
  /// After changes in place: the tools' contact surface found anew (copies: each new owned
  /// particle's slot and its parent's local slot, whose friction history it takes). Collective.
  PetscErrorCode ChangeContactSurface(const std::vector<std::array<PetscInt, 2>> &copies);
  /// The mass-proportional damping coefficient a of C = a M + b K0 (1/s).
  double MassDamping() const { return damping_mass_; }

  /// The rigid tools and their contact with the body.
  ToolContact &Tools() { return tools_; }
  const ToolContact &Tools() const { return tools_; }
  /// Places the tools at `time` for the next evaluations (dynamic).
  void MoveTools(double time) { tools_.MoveTo(time); }
  /// Static: scales gravity and places the tools at load fraction `load`.
  void SetLoad(double load) {
    model_.SetGravityScale(load);
    tools_.MoveToLoad(load);
  }
  /// The largest squared angular frequency the contact adds to the explicit step (Weyl's bound:
  /// the contact stiffness over the lightest surface particle's mass).
  double ContactFrequencySquared() const { return tools_.LargestFrequencySquared(); }

  /// forces = F(positions) - C velocity (velocity null: no damping term). positions ghosted.
  /// cell_pressure: see ForceModel::ComputeForces.
  PetscErrorCode ComputeForces(Vec positions, Vec velocity, Vec forces, ModelEnergy *energy = nullptr,
                               const double *cell_pressure = nullptr) const;
  /// forces -= C velocity (a no-op without damping).
  PetscErrorCode AddDampingForces(Vec velocity, Vec forces) const;
  /// forces -= b K0 velocity, the stiffness-proportional part alone (a no-op without it).
  PetscErrorCode AddStiffnessDampingForces(Vec velocity, Vec forces) const;
  /// acceleration = M^-1 (F(positions) - C velocity), zero on constrained coordinates; forces is work.
  PetscErrorCode ComputeAcceleration(Vec positions, Vec velocity, Vec forces, Vec acceleration) const;
  /// y = mass_shift M v + C v.
  PetscErrorCode ApplyMassAndDamping(double mass_shift, Vec v, Vec y, Vec work) const;

  /// Whether Newton matrices must be symmetric (CG; the default): without the unsymmetric part
  /// of sliding friction's derivative, which a direct solver takes (quadratic convergence).
  void SetSymmetricNewtonMatrix(bool symmetric) { symmetric_matrix_ = symmetric; }
  /// A matrix with the stiffness's layout (bs 3, near-null space). Caller destroys.
  PetscErrorCode CreateMatrix(Mat *matrix) const { return model_.CreateStiffnessMatrix(matrix); }
  /// matrix = K(positions) with the contact stiffness (no constraints applied).
  PetscErrorCode AssembleStiffness(Vec positions, Mat matrix) const;
  /// matrix = K(positions) + mass_shift M + damping_shift C, constrained rows and columns set to
  /// the constraint scale on the diagonal.
  PetscErrorCode AssembleNewtonMatrix(Vec positions, double mass_shift, double damping_shift,
                                      Mat matrix) const;
  /// matrix (holding K) += mass_shift M + damping_shift C, then ConstrainMatrix.
  PetscErrorCode AddMassAndDamping(double mass_shift, double damping_shift, Mat matrix) const;
  /// Constrained rows and columns of matrix set to the constraint scale on the diagonal.
  PetscErrorCode ConstrainMatrix(Mat matrix) const;

  /// 1/2 v^T M v. Collective.
  PetscErrorCode KineticEnergy(Vec velocity, double *kinetic) const;
  /// Volumes, energies (forces evaluated at positions into forces, a work vector) and faces;
  /// velocity may be null. positions ghosted.
  PetscErrorCode Measure(Vec positions, Vec velocity, Vec forces, SystemMeasure &measure) const;

private:
  ForceModel model_;
  BoundaryConditions conditions_;
  ToolContact tools_;
  double damping_mass_ = 0, damping_stiffness_ = 0;
  Mat reference_stiffness_ = nullptr; ///< K0, only with stiffness damping
  /// K0 assembled at the rest positions (anew after a change in place), with stiffness damping.
  PetscErrorCode AssembleReferenceStiffness();
  mutable Vec damping_work_ = nullptr; ///< M v or K0 v of the damping forces (made at first use)
  /// damping_work_, created with the lumped mass's layout when first needed.
  PetscErrorCode DampingWork(Vec *work) const;
  double constraint_scale_ = 1;
  bool symmetric_matrix_ = true;
};

} // namespace mss
