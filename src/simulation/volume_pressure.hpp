// The pressure of the volume-correction term as one unknown per cell, for the integrator that
// treats the volume term implicitly (formulations/implicit_volume.cpp). The volume term's force
// on a cell's corners is -p dV/dP with p = kappa (V - V0) / V0 (MODEL.md); the implicit step
// finds, per cell, the pressure p at which the cell's volume at the end of the step satisfies
//   V(y) - V0 - p / s = 0,   y = y_explicit - dt^2 W G^T p,   s = kappa / V0,
// where G holds the cells' volume gradients (rows) at the start of the step and W the inverse
// lumped masses (zero on constrained coordinates). Newton on p with the Jacobian replaced by
//   S P S,   P = dt^2 G0 W G0^T + 1/s   (G0: the gradients of the rest cells),
// P the mass-weighted Schur complement of the volume constraints at rest: a cell-centred SPD
// matrix with the 27-point pattern of cells sharing a particle, assembled once (own rows only, so
// the assembly is the same at every rank count) and factored once per step size. Every cell is a
// cube at rest, so G0 is known in closed form on every rank, also for the neighbours of a rank's
// cells. S = diag(|G_c| / |G0|) carries each cell's present gradient size into it (applied as
// S^-1 P^-1 S^-1): a stretched cell's volume responds more to its pressure than a rest cell's, and
// with P alone the iteration overshoots and diverges once cells are strongly stretched (springs
// at 100 % strain in a soft body sagging under gravity).
// The KSP (prefix pressure_) applies P^-1: a direct solve up to pressure_direct_cell_limit cells.
#pragma once

#include "simulation/mechanical_system.hpp"

#include <petscao.h>
#include <petscksp.h>

#include <vector>

namespace mss {

/// Up to this many cells P is factored (CHOLMOD, redundantly on every rank: the same arithmetic at
/// every rank count); beyond, one GAMG V-cycle applies P^-1 (the factorization's cost grows like
/// the square of the cell count: 8.7 s and 0.95 GB at 125,000 cells).
constexpr GlobalId pressure_direct_cell_limit = 8000;

class VolumePressure {
public:
  VolumePressure() = default;
  VolumePressure(const VolumePressure &) = delete;
  VolumePressure &operator=(const VolumePressure &) = delete;
  ~VolumePressure();

  /// Builds the cell vectors, the inverse masses and the pattern of P. The system must outlive
  /// this object and have the volume correction with kappa > 0 (nu > 1/4). Collective.
  PetscErrorCode Setup(const MechanicalSystem &system);
  /// Assembles and factors P for the step size dt (again only when dt changes). Collective.
  PetscErrorCode SetStep(double step);
  /// After a separation of the system in place: the inverse masses and the pattern of P anew, P
  /// assembled and factored at the next SetStep; the pressures stay. Collective.
  PetscErrorCode Rebuild();
  /// After a removal of cells in place (`map`: each local cell's index after, -1 where removed):
  /// the cells' vectors and arrays close up over the removed cells (the pressures of the others
  /// stay), the solver is reset, then Rebuild. The cell vectors (Pressure()) are new. Collective.
  PetscErrorCode RemoveCells(const std::vector<PetscInt> &map);

  /// The pressure of every local cell (cell vector, local cell order).
  Vec Pressure() const { return pressure_; }
  /// Sets the pressure to the volume term's own s (V(positions) - V0) (positions ghosted).
  PetscErrorCode SetFromPositions(Vec positions);
  /// residual_c = V_c(positions) - V0 - p_c / s for every local cell (positions ghosted).
  PetscErrorCode Residual(Vec positions, Vec residual) const;
  /// correction = P^-1 residual.
  PetscErrorCode Solve(Vec residual, Vec correction);
  /// Stores the volume gradients of the local cells at positions (ghosted), the G of the step.
  PetscErrorCode SetGradients(Vec positions);
  /// positions (owned) -= dt^2 W G^T correction, G from SetGradients; work: a ghosted particle vector.
  PetscErrorCode Displace(Vec correction, Vec positions, Vec work) const;

  /// The pressure carried on each cell's corner-0 particle (component 0; a particle is corner 0 of
  /// at most one cell), so that checkpoints store it with the particle vectors in natural order.
  PetscErrorCode ToParticleVector(Vec particles) const;
  PetscErrorCode FromParticleVector(Vec particles);

  KSP Solver() const { return solver_; }
  /// W: the inverse lumped mass per coordinate, zero on constrained coordinates (ghosted).
  Vec InverseMass() const { return inverse_mass_; }

private:
  PetscErrorCode BuildPattern();
  /// W from the system's lumped masses and constraints.
  PetscErrorCode SetInverseMass();
  PetscErrorCode AssemblePreconditioner();

  const MechanicalSystem *system_ = nullptr;
  Vec pressure_ = nullptr;
  Vec inverse_mass_ = nullptr;    ///< ghosted particle vector, 0 on constrained coordinates
  std::vector<double> gradients_; ///< 24 per local cell: dV/dP at the step's start
  /// per local cell |G0| / |G| (cell vector): P^-1 is applied as S P0^-1 S, S = diag(scale)
  Vec gradient_scale_ = nullptr, scaled_residual_ = nullptr;
  std::vector<PetscInt> columns_; ///< 27 per local cell: PETSc cell index of each neighbour, -1 if none
  std::vector<double> couplings_; ///< 27 per local cell: (G0 W G0^T) entries of the row
  Mat preconditioner_ = nullptr;
  KSP solver_ = nullptr;
  std::vector<double> compliance_; ///< per local cell: 1 / s = V0 / kappa of its material
  double step_ = 0;
};

} // namespace mss
