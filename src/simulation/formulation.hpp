// How the equations of motion M a = F(x, t) - C v are handed to PETSc TS: one class per
// time-stepping formulation (formulations/...: explicit Verlet, split Verlet, first-order explicit,
// generalized-alpha, first-order implicit), behind this interface. A formulation sets up the TS,
// exposes the current state (x, v), and saves and restores what a checkpoint needs for a bitwise
// restart. It works on the mechanical system only.
#pragma once

#include "io/checkpoint.hpp"
#include "simulation/mechanical_system.hpp"

#include <petscts.h>

#include <array>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace mss {

/// What a restart hands the integrator: the checkpoint's header and particle vectors.
struct RestartData {
  const CheckpointHeader *header = nullptr;
  const std::map<std::string, Vec> *vectors = nullptr;
  bool Active() const { return header != nullptr; }
  /// The named vector, or null.
  Vec Vector(const std::string &name) const;
};

/// What a checkpoint holds of the integrator beyond the time, step, x and v.
struct IntegratorCheckpoint {
  std::vector<std::pair<std::string, Vec>> vectors;
  std::vector<double> scalars;
  double previous_time = 0;
};

/// Sets the default linear solver of a KSP on the system's particles (before KSPSetFromOptions).
using LinearSolverSetup = std::function<PetscErrorCode(KSP)>;

class Formulation {
public:
  /// positions (ghosted) and velocity hold the initial state; the formulation may keep them as
  /// its work vectors, with forces (ghosted), a work vector.
  Formulation(MechanicalSystem &system, const Vec (&vectors)[3]);
  Formulation(const Formulation &) = delete;
  Formulation &operator=(const Formulation &) = delete;
  virtual ~Formulation();

  virtual bool IsExplicit() const = 0;
  /// Whether the volume correction is outside the explicit part (its stiffness then does not
  /// bound the stable step).
  virtual bool VolumeTermImplicit() const { return false; }
  /// Whether the tools' contact force is outside the explicit part (its penalty stiffness then
  /// does not bound the stable step).
  virtual bool ContactTermImplicit() const { return false; }
  /// The largest cell pressure of the initial state (after Setup) when VolumeTermImplicit: its
  /// geometric stiffness stays explicit and enters the stable step.
  virtual double LargestPressure() const { return 0; }
  /// Hands ts its functions and solution (before TSSetFromOptions). linear_solver sets the
  /// default linear solver of implicit methods.
  virtual PetscErrorCode Setup(TS ts, const RestartData &restart, const LinearSolverSetup &linear_solver) = 0;
  /// The current state of ts into Positions() (ghosted) and Velocity().
  virtual PetscErrorCode LoadState(TS ts);
  /// After each step, before the monitors (explicit methods: constrained coordinates exact).
  virtual PetscErrorCode AfterStep(TS ts, double time) { return PETSC_SUCCESS; }
  /// The KSP of the particle-sized linear systems of an implicit method; null when explicit.
  virtual PetscErrorCode LinearSolver(TS ts, KSP *ksp);
  /// Whether the restart carries integrator state that RestoreState hands to ts.
  virtual bool HasState(const RestartData &restart) const { return false; }
  /// Adds the integrator's own state to a checkpoint.
  virtual PetscErrorCode SaveState(TS ts, IntegratorCheckpoint &checkpoint) { return PETSC_SUCCESS; }
  /// Before the first step after a restart.
  virtual PetscErrorCode RestoreState(TS ts, const RestartData &restart) { return PETSC_SUCCESS; }

  Vec Positions() const { return positions_; }
  Vec Velocity() const { return velocity_; }

  /// After an in-place separation of the system, with LoadState done since the last step
  /// (Positions() holds the state, ghosts current): each new owned particle takes the position,
  /// velocity and integrator state of its parent. By default through the integrator's checkpoint
  /// state (CarryState); Verlet and implicit_volume edit theirs directly.
  virtual PetscErrorCode ApplySeparation(TS ts, const DistributedLattice::SeparationUpdate &update);
  /// After an in-place removal of cells, with LoadState done: the dropped particles held at rest
  /// at 0 (as free slots are), their integrator state 0.
  virtual PetscErrorCode ApplyRemoval(TS ts, const DistributedLattice::RemovalUpdate &update);
  /// Before a step (pre-step hook): the integrator's own state a change in place carried
  /// (CarryState), restored where one is pending.
  PetscErrorCode RestoreCarriedState(TS ts);

protected:
  /// After a change in place, with LoadState done: each new owned particle takes its parent's
  /// position and velocity (all parents read first; a ghost parent's after one ghost exchange),
  /// each dropped particle 0, in Positions(), Velocity() and the packed state U = [x; v] of ts.
  PetscErrorCode CarryOwnStates(TS ts, const std::vector<std::array<PetscInt, 2>> &copies,
                                const std::vector<PetscInt> &dropped);
  /// A change in place carried through the state a checkpoint holds (formulation_in_place.cpp):
  /// positions, velocities and the integrator's vectors (SaveState), each new particle's from its
  /// parent (copies: new owned slot, parent's local slot), the dropped particles' 0; then back
  /// into the TS (StoreState, RestoreState) and the operators built for the new pattern.
  PetscErrorCode CarryState(TS ts, const std::vector<std::array<PetscInt, 2>> &copies,
                            const std::vector<PetscInt> &dropped);
  /// Positions() and Velocity() (owned entries) into the TS's solution.
  virtual PetscErrorCode StoreState(TS ts);
  /// After a change in place: the matrices whose pattern follows the particles' cells, anew.
  virtual PetscErrorCode RebuildOperators(TS) { return PETSC_SUCCESS; }
  /// U = [x; v] <-> (x, v), owned coordinates.
  PetscErrorCode Pack(Vec positions, Vec velocity, Vec state) const;
  PetscErrorCode Unpack(Vec state, Vec positions, Vec velocity) const;
  /// A new U = [x; v] holding (positions_, velocity_); caller destroys.
  PetscErrorCode CreatePackedState(Vec *state) const;

  MechanicalSystem &system_;
  // CarryState: the integrator's state edited for a change in place, restored before the next step.
  std::map<std::string, Vec> carried_vectors_; ///< the integrator's own vectors (SaveState's)
  CheckpointHeader carried_header_;
  bool carried_pending_ = false;
  Vec positions_ = nullptr; ///< ghosted
  Vec velocity_ = nullptr;
  Vec forces_ = nullptr; ///< ghosted work vector
  PetscInt coordinates_ = 0;
};

/// The formulation of a TS type (verlet, basicsymplectic, rk/euler/ssp, alpha2, or any other
/// implicit type: beuler, theta, cn, bdf, ...).
/// vectors: positions (ghosted), velocity, forces (ghosted), as for the constructor.
PetscErrorCode CreateFormulation(const std::string &ts_type, MechanicalSystem &system,
                                 const Vec (&vectors)[3], std::unique_ptr<Formulation> &formulation);

// One file each (formulations are created through CreateFormulation).
std::unique_ptr<Formulation> CreateVerletFormulation(MechanicalSystem &, const Vec (&vectors)[3]);
std::unique_ptr<Formulation> CreateImplicitVolumeFormulation(MechanicalSystem &, const Vec (&vectors)[3]);
std::unique_ptr<Formulation> CreateSplitVerletFormulation(MechanicalSystem &, const Vec (&vectors)[3]);
std::unique_ptr<Formulation> CreateFirstOrderExplicitFormulation(MechanicalSystem &, const Vec (&vectors)[3]);
std::unique_ptr<Formulation> CreateGeneralizedAlphaFormulation(MechanicalSystem &, const Vec (&vectors)[3]);
std::unique_ptr<Formulation> CreateFirstOrderImplicitFormulation(MechanicalSystem &, const Vec (&vectors)[3]);

/// The application context of a TS set up by a formulation: the formulation itself.
template <typename Derived> Derived &FormulationOf(void *context) {
  return *static_cast<Derived *>(context);
}

} // namespace mss
