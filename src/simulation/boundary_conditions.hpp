// Boundary conditions on the faces of the bounding box, as prescribed values of single degrees
// of freedom (faces are axis-aligned, so fixed, roller and plate faces all constrain whole
// coordinates). Also measures each face: mean displacement and reaction force.
#pragma once

#include "io/scene.hpp"
#include "partition/distributed_lattice.hpp"

#include <petscvec.h>

#include <array>
#include <vector>

namespace mss {

/// What the summary reports for one face.
struct FaceMeasure {
  Eigen::Vector3d mean_displacement = Eigen::Vector3d::Zero();
  Eigen::Vector3d reaction = Eigen::Vector3d::Zero(); ///< total force the support exerts on the body
  GlobalId particles = 0;
  GlobalId constrained = 0; ///< constrained degrees of freedom
};

class BoundaryConditions {
public:
  /// Collects the constrained degrees of freedom of the owned particles; reference (the rest
  /// positions) must outlive the conditions. Where two faces
  /// constrain the same coordinate (an edge), the later face in x0, x1, y0, y1, z0, z1 wins.
  PetscErrorCode Setup(const DistributedLattice &lattice, const Scene &scene, Vec reference);
  /// After an in-place separation: the new owned particles (slots, increasing, past every
  /// particle the conditions hold) take the conditions of their lattice point; they were free slots,
  /// which every method keeps at rest (constrained to 0) until a particle takes them.
  PetscErrorCode AddParticles(const std::vector<PetscInt> &slots);
  /// After an in-place removal: the dropped owned particles (slots) lose their conditions and
  /// faces and are held at 0, as free slots are. Collective.
  PetscErrorCode DropParticles(const std::vector<PetscInt> &slots);

  /// Global (PETSc) row indices of the constrained owned coordinates, increasing.
  const std::vector<PetscInt> &ConstrainedRows() const {
    if (rows_stale_) ListRows(); // after AddParticles: listed when an implicit method asks
    return rows_;
  }
  GlobalId GlobalConstrainedCount() const { return global_count_; }

  /// Load factor of a face at time t (dynamic: t / ramp, capped at 1) and its rate.
  static double RampFactor(double ramp, double time) { return ramp > 0 ? std::min(1.0, time / ramp) : 1.0; }
  static double RampRate(double ramp, double time) { return ramp > 0 && time < ramp ? 1.0 / ramp : 0.0; }

  /// Sets the constrained coordinates of positions to X0 + s u, where s is the face's ramp
  /// factor at `time` (dynamic) or `load` for every face (static: load = fraction of the load).
  PetscErrorCode SetPositions(Vec positions, double time, double load, bool statics) const;
  /// residual[c] = scale (x[c] - prescribed[c]) on the constrained coordinates (same rules as
  /// SetPositions).
  PetscErrorCode SetConstraintResidual(Vec positions, double time, double load, bool statics, double scale,
                                       Vec residual) const;
  /// Sets the constrained coordinates of raw owned arrays of positions and velocities to their
  /// prescribed values at `time` (dynamic): keeps explicit methods exact across ramp kinks.
  void SetPrescribedState(PetscScalar *positions, PetscScalar *velocity, double time) const {
    for (const Constraint &c : constraints_) {
      positions[c.local] = c.reference + RampFactor(c.ramp, time) * c.displacement;
      velocity[c.local] = RampRate(c.ramp, time) * c.displacement;
    }
    ForEachHeldCoordinate([&](PetscInt q) { positions[q] = velocity[q] = 0; });
  }
  /// Sets the constrained coordinates of velocity to the ramp rate times u (dynamic).
  PetscErrorCode SetVelocities(Vec velocity, double time) const;
  /// Sets the constrained coordinates of vector to value.
  PetscErrorCode SetConstrained(Vec vector, double value) const;
  /// Sets the constrained coordinates of vector to those of source.
  PetscErrorCode CopyConstrained(Vec source, Vec vector) const;

  /// Mean displacement of every face's particles, and the reaction (minus the model force on its
  /// constrained coordinates, i.e. what the support must supply in equilibrium).
  PetscErrorCode Measure(Vec positions, Vec forces, std::array<FaceMeasure, face_count> &faces) const;

private:
  /// Adds the constraints of owned particle p (of lattice point `index`) and its faces.
  void AddParticle(PetscInt p, const std::array<GlobalId, 3> &index, const PetscScalar *reference);
  /// rows_ from constraints_ and the held slots.
  void ListRows() const;
  /// Calls visit(q) for every owned coordinate held at 0: the free slots' and the dropped particles'.
  template <typename Visit> void ForEachHeldCoordinate(Visit &&visit) const {
    for (PetscInt q = 3 * free_begin_; q < 3 * free_end_; ++q)
      visit(q);
    for (PetscInt p : dropped_)
      for (int d = 0; d < 3; ++d)
        visit(3 * p + d);
  }
  struct Constraint {
    PetscInt local; ///< owned coordinate index 3 p + d
    int face;
    double reference, displacement, ramp;
  };
  const DistributedLattice *lattice_ = nullptr;
  std::vector<Constraint> constraints_;
  mutable std::vector<PetscInt> rows_;
  mutable bool rows_stale_ = false;
  std::array<std::vector<PetscInt>, face_count> face_particles_; ///< owned particle indices per face
  Vec reference_ = nullptr; ///< reference positions (the model's; it outlives the conditions)
  std::array<FaceCondition, face_count> faces_;
  PetscInt free_begin_ = 0, free_end_ = 0; ///< owned free slots (spare slots): held at 0
  std::vector<PetscInt> dropped_;          ///< owned slots of dropped particles: held at 0
  GlobalId global_count_ = 0;
};

} // namespace mss
