// Parallel evaluation of the hybrid mass-spring model on the distributed lattice: forces and
// energy (springs, volume correction, gravity), the exact Jacobian assembled into a bs = 3 AIJ
// matrix with the rigid-body near-null space, lumped masses and cell volume statistics. Each
// rank loops over its own cells and calls the pure element kernels; ghost positions come in
// and ghost forces go back through the ghosted PETSc vectors.
#pragma once

#include "model/material.hpp"
#include "partition/assembly_rounds.hpp"
#include "partition/distributed_lattice.hpp"
#include "simulation/force_batches.hpp"

#include <Eigen/Dense>
#include <petscmat.h>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace mss {

/// Energies of the model, summed over all ranks.
struct ModelEnergy {
  double spring = 0;
  double volume = 0;
  double gravity = 0; ///< potential energy of gravity, -sum m g . x
  double Elastic() const { return spring + volume; }
  double Potential() const { return spring + volume + gravity; }
};

/// Cell volume statistics, over all ranks.
struct VolumeStatistics {
  double total = 0;           ///< sum of the approximate cell volumes V
  double minimum_ratio = 1;   ///< min V/V0
  GlobalId minimum_cell = -1; ///< natural id of the cell with min V/V0
  double maximum_spring_strain = 0;
  std::vector<double> material_total;         ///< per material (ForceModel::Materials order)
  std::vector<double> material_minimum_ratio; ///< per material
};

class ForceModel;

/// A set-up after a topology change (on the same partition) may take the classification of the
/// cells the change did not reach (ClassifyCells: their class and the springs they own) from the
/// model of the lattice before it, which must have kept it (KeepClassification).
struct ClassificationReuse {
  const ForceModel *previous = nullptr;
  const std::vector<bool> *changed = nullptr; ///< per cell of the box: whether the change reached it
};

class ForceModel {
public:
  ForceModel();
  ForceModel(const ForceModel &) = delete;
  ForceModel &operator=(const ForceModel &) = delete;
  ~ForceModel();

  /// The lattice must outlive the model. materials: one per label of the lattice, in the order
  /// of its Labels(); each cell takes its label's.
  PetscErrorCode Setup(const DistributedLattice &lattice, const std::vector<Material> &materials,
                       const Eigen::Vector3d &gravity);
  /// The same, reusing what `reuse` allows.
  PetscErrorCode Setup(const DistributedLattice &lattice, const std::vector<Material> &materials,
                       const Eigen::Vector3d &gravity, const ClassificationReuse &reuse);
  /// Keeps each cell's classification for a later set-up to reuse (scenes whose topology changes).
  void KeepClassification(bool keep) { keep_classification_ = keep; }
  /// One material for every cell.
  PetscErrorCode Setup(const DistributedLattice &lattice, const Material &material,
                       const Eigen::Vector3d &gravity) {
    return Setup(lattice, std::vector<Material>(lattice.GetLattice().Labels().size(), material), gravity);
  }

  const DistributedLattice &Lattice() const { return *lattice_; }
  /// The materials and their element constants (one per label, Lattice().GetLattice().Labels()).
  const std::vector<Material> &Materials() const { return materials_; }
  const std::vector<ElementConstants> &MaterialConstants() const { return constants_; }
  /// Material index of each local cell, and that cell's constants.
  const std::vector<std::uint16_t> &CellMaterials() const { return cell_materials_; }
  const ElementConstants &Constants(PetscInt cell) const { return constants_[cell_materials_[cell]]; }
  /// What depends only on the lattice spacing (rest lengths and volume), the same in every material.
  const ElementConstants &Geometry() const { return constants_.front(); }
  /// Scales gravity (static load stepping); 1 by default.
  void SetGravityScale(double scale) { scaled_gravity_ = scale * gravity_; }
  bool HasVolumeCorrection() const;
  /// Names of the active force terms, e.g. {"springs", "volume_correction", "gravity"}.
  std::vector<std::string> ActiveTerms() const;

  /// Reference (rest) positions, a ghosted vector. Owned by the model.
  Vec ReferencePositions() const { return reference_; }
  /// Lumped mass per particle, repeated on its 3 components (global vector). Owned by the model.
  Vec LumpedMass() const { return mass_; }

  /// forces = internal + gravity forces at positions (both ghosted particle vectors). When
  /// energy is not null it receives the energies (one reduction). cell_pressure, when not null,
  /// holds one pressure per local cell used by the volume term instead of kappa (V - V0)/V0.
  PetscErrorCode ComputeForces(Vec positions, Vec forces, ModelEnergy *energy,
                               const double *cell_pressure = nullptr) const;
  /// Number of contiguous row batches (interior, boundary, interface) of this rank's hot loop.
  std::array<size_t, 3> RowBatchCounts() const {
    return {rows_.Count(true) + interior_.rows.size(), rows_.Count(false) + boundary_.rows.size(),
            interface_.rows.size()};
  }
  /// Applies an in-place separation of the distributed lattice (ApplySeparation, done): the
  /// cells it reached leave their batches for batches of their own, classified anew; the masses
  /// and reference positions of the particles at the points it split are set. No communication.
  PetscErrorCode ApplySeparation(const DistributedLattice::SeparationUpdate &update);
  /// Applies an in-place removal of the distributed lattice (ApplyRemoval, done): the batches
  /// holding a removed cell or a cell next to one are skipped, the cells left of them get batches
  /// of their own, every per-cell array closes up over the removed cells, and the masses of the
  /// particles the removed cells used are summed anew (0 where dropped).
  PetscErrorCode ApplyRemoval(const DistributedLattice::RemovalUpdate &update);
  /// Number of local cells that separations took out of the batches (evaluated in their own).
  size_t SeparatedCellCount() const { return reached_cells_.size(); }
  /// Number of local cells evaluated in row batches (the rest are gathered).
  size_t CellsInRowBatches() const;
  /// The local cells outside the interior class (a cell of that class has all 26 neighbours, of
  /// its material, and no corner split by a separated face), in local order.
  const std::vector<PetscInt> &NonInteriorCells() const {
    if (non_interior_stale_) ListNonInteriorCells(); // after separations: listed when asked
    return non_interior_cells_;
  }
  /// Energies only: the hot loop's (its forces are not kept).
  PetscErrorCode ComputeEnergy(Vec positions, ModelEnergy &energy) const;
  /// A new stiffness matrix, preallocated for the lattice, bs = 3, with the rigid-body near-null
  /// space attached. Caller destroys.
  PetscErrorCode CreateStiffnessMatrix(Mat *stiffness) const;
  /// stiffness = Hessian of the potential energy at positions (assembled, all entries): exact, or
  /// its positive semidefinite part (compressed springs without negative transverse stiffness,
  /// volume term without d2V), as chosen by SetPositiveSemidefiniteHessian.
  PetscErrorCode AssembleStiffness(Vec positions, Mat stiffness) const;
  /// Whether AssembleStiffness drops the indefinite parts of the Hessian (for CG and AMG, which
  /// need a positive definite matrix; Newton then converges linearly near the solution instead of
  /// quadratically, to the same equilibrium since the forces are unchanged).
  void SetPositiveSemidefiniteHessian(bool positive) { positive_semidefinite_ = positive; }
  bool PositiveSemidefiniteHessian() const { return positive_semidefinite_; }
  /// Volume ratio and spring strain statistics at positions (the largest spring strain 0 unless
  /// with_spring_strain: the state checks between steps need the volumes only).
  PetscErrorCode ComputeVolumeStatistics(Vec positions, VolumeStatistics &statistics,
                                         bool with_spring_strain = true) const;
  /// Per local cell: V/V0 and the largest spring strain |L - L0|/L0 (for output).
  PetscErrorCode ComputeCellFields(Vec positions, std::vector<double> &volume_ratio,
                                   std::vector<double> &spring_strain) const;

private:
  /// The hot loop on local arrays (ghosts included): f = the sum of every local cell's forces, and
  /// its spring and volume energies to energies[0..1] when not null.
  void CellForces(const PetscScalar *x, PetscScalar *f, double *energies, const double *cell_pressure) const;
  /// -sum m g . x over the owned particles (mass: the lumped masses, x: owned positions).
  double GravityEnergy(const PetscScalar *mass, const PetscScalar *owned_positions) const;
  /// ComputeCellFields, the spring strains 0 unless with_strain.
  PetscErrorCode CellFields(Vec positions, bool with_strain, std::vector<double> &volume_ratio,
                            std::vector<double> &spring_strain) const;
  /// Adds the element Hessians of `cells` (x: local positions) to the rows of their corners in
  /// assembly round `round`.
  PetscErrorCode AddCellHessians(const PetscScalar *x, const std::vector<PetscInt> &cells, PetscInt round,
                                 Mat stiffness) const;
  /// Fills the batches of the hot loop from the classification of the cells.
  void ClassifyCells(const ClassificationReuse &reuse);
  struct Classification; ///< each local cell's class, key and owned springs (force_model_classification.hpp)
  /// The classification of every local cell: copied from reuse.previous for the cells out of the
  /// change's reach, found for the others; with_splits false: as if no face were separated.
  void FindClassification(const ClassificationReuse &reuse, bool with_splits, Classification &found) const;
  /// Appends the classification of local cell c (lattice index `index`, id `id`) to `found`.
  void ClassifyCell(const std::array<GlobalId, 3> &index, GlobalId id, PetscInt c, bool with_splits,
                    Classification &found) const;
  // In-place separations (force_model_separation.cpp).
  /// Which batch holds each local cell (batch_of_cell_), after the batches are built.
  void IndexBatches();
  /// Takes the batches holding any of `cells` (local, increasing) out of the loop, their cells
  /// into the separated cells' batches, and classifies `cells` anew there.
  void SeparateCells(const std::vector<PetscInt> &cells);
  /// Skips every batch holding one of `cells` (increasing); returns the cells of those batches
  /// and `cells` (increasing).
  std::vector<PetscInt> TakeOutBatches(const std::vector<PetscInt> &cells);
  /// The cells taken out (`moved`, increasing) join reached_cells_; those not reached before and
  /// those in `changed` are classified anew; their batches are built anew.
  void ClassifyReached(const std::vector<PetscInt> &moved, const std::vector<PetscInt> &changed);
  // In-place removals (force_model_removal.cpp).
  void CloseUpCells(const std::vector<PetscInt> &map);
  /// The separated cells' batches from their classification.
  void BuildSeparatedBatches();
  /// non_interior_cells_: the batches' own outside the interior class, and the separated cells'.
  void ListNonInteriorCells() const;
  /// The lumped mass of each of the local `particles` from the cells around its lattice point
  /// that use it (owned and ghost entries alike, no communication).
  PetscErrorCode SetSplitPointMasses(const std::vector<PetscInt> &particles);
  /// The reference positions of the given local slots: their lattice points'.
  PetscErrorCode SetRestPositions(const std::vector<PetscInt> &particles);
  /// Material index of every label (0 for labels absent from the lattice).
  std::vector<std::uint16_t> LabelMaterials() const;

  const DistributedLattice *lattice_ = nullptr;
  std::vector<Material> materials_;
  std::vector<ElementConstants> constants_;
  std::vector<std::uint16_t> cell_materials_;
  Eigen::Vector3d gravity_ = Eigen::Vector3d::Zero(), scaled_gravity_ = Eigen::Vector3d::Zero();
  bool has_gravity_ = false;
  bool positive_semidefinite_ = false; ///< see SetPositiveSemidefiniteHessian
  Vec reference_ = nullptr, mass_ = nullptr;
  // Spring ownership for the explicit hot loop (force_batches.hpp).
  RowBatches rows_;
  CellBatches interior_, boundary_, interface_;
  mutable std::vector<PetscInt> non_interior_cells_;
  mutable bool non_interior_stale_ = false;
  // With spare slots: the cells taken out of the batches above by separations (increasing), their
  // classification (in that order) and batches, evaluated after the others; where each local cell
  // sits in the batches above.
  std::vector<PetscInt> reached_cells_;
  std::unique_ptr<Classification> reached_classification_;
  CellBatches reached_interior_, reached_boundary_, reached_interface_;
  std::vector<std::uint32_t> batch_of_cell_;
  std::vector<PetscInt> base_non_interior_cells_; ///< of the batches above, at set-up
  std::vector<std::uint16_t> label_materials_;    ///< LabelMaterials()
  bool keep_classification_ = false;
  std::unique_ptr<Classification> classification_;           ///< kept by KeepClassification
  mutable ISLocalToGlobalMapping local_to_global_ = nullptr; ///< created with the first matrix
  mutable AssemblyRounds assembly_rounds_;                   ///< computed at the first assembly
};

/// Log events registered once by RegisterModelEvents.
struct ModelEvents {
  PetscLogEvent force = 0, jacobian = 0, ghost_exchange = 0;
};
const ModelEvents &GetModelEvents();

} // namespace mss
