// A simulation: the scene, the distributed lattice, the force model, the boundary conditions
// and the state, plus the run record. Setup builds everything a scene needs and nothing more;
// Run dispatches to the static (SNES) or dynamic (TS) solver; Finish writes summary.json and
// final.h5.
#pragma once

#include "io/label_image.hpp"
#include "io/checkpoint.hpp"
#include "io/frames.hpp"
#include "io/history_file.hpp"
#include "io/scene.hpp"
#include "io/summary.hpp"
#include "simulation/formulation.hpp"
#include "simulation/mechanical_system.hpp"
#include "simulation/topology_events.hpp"

#include <cmath>
#include <functional>
#include <map>
#include <memory>

namespace mss {

/// PETSc log stages of a run.
struct RunStages {
  PetscLogStage setup = 0, solve = 0, output = 0;
};

/// What carries a run's state through a change applied in place (Simulation::ChangeInPlace): a
/// dynamic run's formulation (Formulation::ApplyRemoval, ApplySeparation), a static run's
/// positions.
struct StateCarrier {
  std::function<PetscErrorCode(const DistributedLattice::RemovalUpdate &)> removal;
  std::function<PetscErrorCode(const DistributedLattice::SeparationUpdate &)> separation;
};

class Simulation {
public:
  Simulation() = default;
  Simulation(const Simulation &) = delete;
  Simulation &operator=(const Simulation &) = delete;
  ~Simulation();

  /// Makes Setup continue from a checkpoint (call before Setup).
  void SetRestart(const std::string &path, const CheckpointHeader &header) {
    restart_path_ = path;
    restart_header_ = header;
  }
  /// A restart from a checkpoint, or a run continuing after a topology change (its state in memory).
  bool IsRestart() const { return !restart_path_.empty() || continuing_; }
  /// Whether the lattice changed since the state the run continues from was saved.
  bool TopologyChanged() const { return continuing_; }
  const CheckpointHeader &RestartHeader() const { return restart_header_; }
  /// The checkpoint's header and particle vectors (position, velocity, integrator state); empty
  /// when not a restart.
  RestartData Restart() const {
    return IsRestart() ? RestartData{&restart_header_, &restart_vectors_} : RestartData{};
  }
  /// Writes a checkpoint of the named vectors at (time, step, dt). Collective.
  PetscErrorCode WriteCheckpoint(double time, PetscInt step, double dt, double previous_time,
                                 const std::vector<std::pair<std::string, Vec>> &vectors,
                                 const std::vector<double> &integrator_scalars, std::string &path);

  /// The run's topology changes: what finds them and what they did (topology_events.hpp).
  TopologyEvents &Topology() { return topology_; }
  /// Applies a topology change between steps (topology_change.cpp): the lattice changes, is
  /// partitioned anew (balancing the ranks) and the mechanical system rebuilt; `state` (the run's
  /// particle vectors: position, velocity, the integrator's and the tools' state, at `header`'s
  /// time) moves in the natural order to the new particles, each from the particle it was split
  /// from; the run then continues from it as from a checkpoint. Collective.
  PetscErrorCode ChangeTopology(const TopologyChange &change, const CheckpointHeader &header,
                                const std::vector<std::pair<std::string, Vec>> &state);
  /// Applies what it can of a change in place (topology_in_place.cpp; the distributed lattice
  /// keeps spare slots in every scene that changes its topology): removals that make no particle
  /// and leave the ranks balanced, separations whose particles fit the spare slots of every rank;
  /// every formulation carries its state through (Formulation::ApplySeparation, ApplyRemoval). The system and
  /// `formulation`'s state are edited where the change reached; the run goes on with the same
  /// vectors and TS. What was applied leaves `change`; what is left there ChangeTopology must
  /// apply. Collective.
  PetscErrorCode ChangeInPlace(TopologyChange &change, double time, const StateCarrier &carrier);
  /// Whether the system was edited by a removal in place since it was set up: a restart would
  /// not build the same batches, so the run sets up anew at its next checkpoint
  /// (TopologyChange::set_up_anew).
  bool RemovedInPlace() const { return removed_in_place_; }
  /// The step of the last checkpoint written, -1 if none.
  PetscInt CheckpointStep() const { return checkpoint_step_; }
  /// The run's state as a checkpoint holds it (tools' vectors added to `vectors`: caller destroys
  /// those past `vectors`' first size). Collective.
  PetscErrorCode CheckpointState(double time, PetscInt step, double dt, double previous_time,
                                 const std::vector<double> &integrator_scalars, CheckpointHeader &header,
                                 std::vector<std::pair<std::string, Vec>> &vectors);

  /// Builds the lattice, partition, model and boundary conditions; checks the output directory.
  PetscErrorCode Setup(MPI_Comm comm, const Scene &scene);
  /// Runs the static or dynamic problem. A run that fails (no convergence, blow-up) returns
  /// normally with Summary().status saying why.
  PetscErrorCode Run();
  /// Measures the final state and writes summary.json and final.h5.
  PetscErrorCode Finish();

  bool Succeeded() const { return summary_.status == "ok"; }
  const RunSummary &Summary() const { return summary_; }

  // Accessors for the solvers.
  MPI_Comm Comm() const { return comm_; }
  const Scene &GetScene() const { return scene_; }
  const DistributedLattice &Lattice() const { return *distributed_; }
  /// The whole lattice (every rank holds it: box size and cell mask).
  const mss::Lattice &GlobalLattice() const { return lattice_; }
  MechanicalSystem &System() { return *system_; }
  ForceModel &Model() { return system_->Model(); }
  const BoundaryConditions &Conditions() const { return system_->Conditions(); }
  Vec Positions() const { return positions_; }
  Vec Forces() const { return forces_; }
  /// Velocities exist only for dynamic problems (created by the dynamic solver).
  Vec &Velocities() { return velocities_; }
  RunSummary &MutableSummary() { return summary_; }
  /// Writes a frame and a row of DIR/history.csv (time, volume, energies, face reactions) when
  /// frames were asked for (output_interval > 0); else does nothing. velocity may be null.
  PetscErrorCode WriteFrame(double time, Vec positions, Vec velocity);
  /// Whether a frame is due at `time` (dynamic: every output_interval of simulated time).
  bool FrameDue(double time) const;
  /// Prints on rank 0.
  PetscErrorCode Print(const char *format, ...) const;

private:
  // The steps of Setup, in order.
  PetscErrorCode RegisterStages();
  PetscErrorCode BuildLattice();
  PetscErrorCode PrepareOutput();
  PetscErrorCode SetupState();
  PetscErrorCode SetupFrames();
  PetscErrorCode RecordSetup();
  /// A restart: the checkpoint's topology changes applied to the lattice.
  PetscErrorCode ApplySavedTopology();
  /// A restart on the rank count of its checkpoint, after topology changes: the partition the run
  /// had (so that the restart is bitwise); else null (partition anew).
  const BlockPartition *SavedPartition();
  /// The steps of ChangeTopology (topology_change.cpp).
  PetscErrorCode MoveState(const mss::Lattice &before, const DistributedLattice &distributed,
                           const std::vector<std::pair<std::string, Vec>> &state, bool repartitioned);
  PetscErrorCode ReplaceSystem(std::unique_ptr<DistributedLattice> distributed,
                               const CheckpointHeader &header, const ClassificationReuse &reuse);
  /// The summary's and the stdout line's account of the lattice after a change.
  PetscErrorCode RecordTopology(double time, double seconds, bool rebalanced, bool in_place);
  /// The columns of history.csv.
  std::vector<std::string> HistoryColumns() const;
  /// The tools' part of the summary.
  void RecordTools();

  MPI_Comm comm_ = MPI_COMM_NULL;
  Scene scene_;
  mss::Lattice lattice_;
  LabelImage label_image_;                   ///< lattice_labels: the image's geometry
  std::vector<Material> materials_;          ///< one per label of lattice_
  std::vector<double> material_fingerprint_; ///< MaterialFingerprint(), for the checkpoints
  // rebuilt by a topology change (topology_change.cpp); the system refers to the lattice
  std::unique_ptr<DistributedLattice> distributed_ = std::make_unique<DistributedLattice>();
  std::unique_ptr<MechanicalSystem> system_ = std::make_unique<MechanicalSystem>();
  Vec positions_ = nullptr, forces_ = nullptr, velocities_ = nullptr;
  RunSummary summary_;
  RunStages stages_;
  std::unique_ptr<FrameWriter> frames_; ///< only when output_interval > 0
  HistoryFile history_;                 ///< a row per frame
  std::string restart_path_;
  CheckpointHeader restart_header_;
  std::map<std::string, Vec> restart_vectors_;
  bool holds_output_lock_ = false, created_output_directory_ = false;
  bool continuing_ = false;       ///< after a topology change: the restart data are in memory
  bool removed_in_place_ = false; ///< RemovedInPlace()
  PetscInt checkpoint_step_ = -1; ///< CheckpointStep()
  TopologyEvents topology_;
  BlockPartition saved_partition_;           ///< SavedPartition()
  std::vector<std::string> own_checkpoints_; ///< this run's checkpoint files, oldest first (rank 0)
  double next_frame_time_ = 0;
  double start_seconds_ = 0;
};

/// The first multiple of interval (> 0) after time, times within 1e-9 interval of a multiple
/// counting as on it.
inline double NextMultiple(double time, double interval) {
  return (std::floor(time / interval + 1e-9) + 1) * interval;
}

/// The solvers, one file each.
PetscErrorCode RunStatic(Simulation &simulation);
PetscErrorCode RunDynamic(Simulation &simulation);

} // namespace mss
