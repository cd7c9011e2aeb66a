// DIR/summary.json: the record of a run, written by rank 0 at the end of every run, success or
// failure. Plain data in, JSON out; no MPI beyond the rank check.
#pragma once

#include "io/label_image.hpp"
#include "io/scene.hpp"

#include "common/petsc_compat.hpp"

#include <Eigen/Dense>

#include <array>
#include <string>
#include <vector>

namespace mss {

struct FaceSummary {
  std::string condition;
  GlobalId particles = 0;
  Eigen::Vector3d mean_displacement = Eigen::Vector3d::Zero();
  Eigen::Vector3d reaction = Eigen::Vector3d::Zero();
};

/// A tool after the last step: what it felt and where it was.
struct ToolSummary {
  std::string name, shape, motion;
  Eigen::Vector3d force = Eigen::Vector3d::Zero(); ///< of the body on the tool (N)
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  GlobalId contacts = 0;
  double stiffness = 0, friction = 0;
  /// Live input: wall seconds per sample interval, whole and less the wait for the client
  /// (median, 99th percentile, largest), and the number of samples.
  long long samples = 0;
  std::array<double, 3> sample_seconds = {0, 0, 0}, compute_seconds = {0, 0, 0};
};

/// The cells of one label (material) and their volume.
struct LabelSummary {
  int label = 1;
  GlobalId cells = 0;
  double young_modulus = 0, poisson_ratio = 0, density = 0;
  double volume_initial = 0, volume_final = 0, minimum_volume_ratio = 1;
};

/// lattice_labels: the label file, its geometry as read, and the lattice made of it.
struct LabelImageSummary {
  std::string file;
  LabelImage image;
  std::array<GlobalId, 3> cells = {0, 0, 0};
  double spacing = 0;
};

/// realtime true: how far the wall clock got ahead of simulated time.
struct RealtimeSummary {
  bool enabled = false;
  double lag_maximum = 0, lag_final = 0; ///< seconds
  long long steps = 0, steps_late = 0;
};

/// Topology changes of the run (resection, cutting, tearing).
struct TopologySummary {
  bool enabled = false;
  long long events = 0, removed_cells = 0, cut_faces = 0, torn_faces = 0;
  long long separated_faces = 0, removed_cells_total = 0; ///< of the final lattice
  double rebuild_seconds = 0, detect_seconds = 0;
  long long rebalances = 0; ///< changes after which the cells were partitioned anew
  double rebalance_seconds = 0;
  long long in_place = 0; ///< changes applied in place (the system edited where reached)
  double in_place_seconds = 0;
  /// set-ups at a checkpoint after removals in place (so that a restart continues bit for bit)
  long long checkpoint_setups = 0;
  double checkpoint_setup_seconds = 0;
};

struct RunSummary {
  std::string status = "ok"; ///< "ok" or the reason the run stopped
  std::string problem;
  std::string integrator;        ///< TS type (dynamic) or SNES/KSP/PC (static)
  std::string integrator_choice; ///< dynamic: "given" (ts_type set) or why the default was picked
  std::string linear_solver; ///< implicit: "direct", "gamg" or "cell_multigrid" (before -pc_type), empty when
                             ///< explicit
  std::string jacobian;      ///< Newton matrix of implicit solves: "exact" or "positive", empty when explicit
  double time = 0;
  PetscInt steps = 0;
  double dt = 0;
  double stable_dt = 0; ///< explicit estimate (dynamic), 0 if not computed
  double wall_seconds = 0, loop_seconds = 0, setup_seconds = 0;
  int ranks = 1;
  GlobalId cells = 0, particles = 0;
  double volume_initial = 0, volume_final = 0, minimum_volume_ratio = 1;
  double energy_elastic = 0, energy_kinetic = 0, energy_gravity = 0;
  PetscInt nonlinear_iterations = 0, linear_iterations = 0, rejected_steps = 0;
  std::vector<std::string> active_terms;
  std::array<FaceSummary, face_count> faces;
  std::vector<ToolSummary> tools;
  std::vector<LabelSummary> labels; ///< one per label (a single label 1 without a label map)
  LabelImageSummary label_image;    ///< file empty: no label map
  RealtimeSummary realtime;
  TopologySummary topology;
  // partition
  GlobalId cells_per_rank_max = 0, ghosts_per_rank_max = 0;
  double cells_per_rank_mean = 0, ghosts_per_rank_mean = 0;
  int partition_block = 1;
  std::string calibration;
  std::string simd; ///< instruction set of the explicit hot loop (baseline, avx2, avx512)
};

/// The summary as JSON text (non-finite numbers become null).
std::string SummaryJson(const RunSummary &summary);

/// Writes directory/summary.json on rank 0 (atomically). Collective.
PetscErrorCode WriteSummary(MPI_Comm comm, const std::string &directory, const RunSummary &summary);

} // namespace mss
