// The topology changes of a dynamic run, found after each accepted step (docs/topology.md):
//   - resection: at remove_NAME_time, the cells whose centre (mean of their corners, now) lies in
//     the region are removed;
//   - cutting: a tool with tool_NAME_cuts has a blade, its capsule's axis segment; the faces
//     between two cells whose dual edge (cell centre - face centre - neighbour's centre) crosses
//     the surface the blade swept over its last lattice spacing h of travel are separated (a
//     trail of h, not only the last step's sweep, so that tissue moving against the blade between
//     two steps is still cut);
//   - tearing: the face between cells c and n along an axis is separated when the mean of their
//     axial strains e (the mean engineering strain of a cell's 4 edges along that axis) exceeds
//     material_tear_strain (static problems: only the most strained face at a time, the
//     equilibrium solved again before the next).
// Each rank tests its own cells with its local positions (ghosts current); the ranks' findings are
// gathered so that every rank applies the same change to its copy of the lattice.
#pragma once

#include "io/scene.hpp"
#include "simulation/mechanical_system.hpp"

#include <vector>

namespace mss {

/// A change of the lattice's topology, the same on every rank.
struct TopologyChange {
  std::vector<GlobalId> removed_cells;   ///< increasing
  std::vector<GlobalId> separated_faces; ///< increasing (Lattice::FaceId)
  GlobalId cut_faces = 0, torn_faces = 0;
  /// The system is set up anew even without a change (at a checkpoint after removals in place).
  bool set_up_anew = false;
  bool Empty() const { return removed_cells.empty() && separated_faces.empty(); }
};

/// A change that leaves the most loaded rank with more than (1 + this) times the mean of the cells
/// partitions the cells anew.
constexpr double rebalance_tolerance = 0.1;

/// How many changes a run made, for summary.json.
struct TopologyCounts {
  GlobalId events = 0;                 ///< steps after which the topology changed
  GlobalId removed_cells = 0;          ///< by resection
  GlobalId cut_faces = 0;              ///< separated by a blade
  GlobalId torn_faces = 0;             ///< separated by tearing
  GlobalId rebalances = 0;             ///< changes after which the cells were partitioned anew
  double rebuild_seconds = 0;          ///< wall time spent rebuilding the distributed system
  double rebalance_seconds = 0;        ///< of that, in the rebuilds that partitioned anew
  double detect_seconds = 0;           ///< wall time spent finding the changes
  GlobalId in_place = 0;               ///< changes applied in place (Simulation::ChangeInPlace)
  double in_place_seconds = 0;         ///< wall time spent applying them
  GlobalId checkpoint_setups = 0;      ///< set-ups at a checkpoint after removals in place
  double checkpoint_setup_seconds = 0; ///< wall time spent in them
};

class TopologyEvents {
public:
  /// The scene's resections, blades and tear strain; a restart hands over the saved state
  /// (Scalars()) and the time it restarts at.
  void Setup(const Scene &scene, const std::vector<double> &saved, double start_time);
  bool Active() const { return active_; }
  /// Finds the changes due after the step that reached `time`. positions: ghosted, ghosts current.
  /// Collective.
  PetscErrorCode Detect(const MechanicalSystem &system, Vec positions, double time, TopologyChange &change);
  /// The state a restart needs: which removals are done, the blades' last positions.
  std::vector<double> Scalars() const;
  TopologyCounts &Counts() { return counts_; }
  /// After a change, in place or set up anew (cells' corners and particles changed): the next
  /// check for tears measures every cell.
  void ForgetTearCheck() { tear_check_recorded_ = false; }
  const TopologyCounts &Counts() const { return counts_; }

private:
  /// The blade's segment at two detections: the quadrilateral it swept.
  struct Sweep {
    Eigen::Vector3d a0, b0, a1, b1;
    double travel = 0; ///< distance its centre moved
  };
  struct Blade {
    size_t tool = 0;
    Eigen::Vector3d previous = Eigen::Vector3d::Zero(); ///< centre at the last detection
    std::vector<Sweep> trail; ///< the sweeps of its last lattice spacing of travel, oldest first
  };
  PetscErrorCode DetectRemovals(const MechanicalSystem &system, const PetscScalar *x, double time,
                                std::vector<GlobalId> &cells);
  PetscErrorCode DetectCuts(const MechanicalSystem &system, const PetscScalar *x,
                            std::vector<GlobalId> &faces);
  /// The largest distance of a local particle (positions x, ghosts included) from its rest place.
  PetscErrorCode LargestDisplacement(const MechanicalSystem &system, const PetscScalar *x, double &largest);
  PetscErrorCode DetectTears(const MechanicalSystem &system, const PetscScalar *x,
                             std::vector<GlobalId> &faces);
  /// Whether no local cell can have an edge longer than h (1 + tear strain): the longest edge at
  /// the last full check plus twice the largest distance a local particle moved since then is
  /// shorter (an edge's length changes by at most that much). Else the caller checks every cell.
  bool TearsExcluded(const DistributedLattice &lattice, const PetscScalar *x, double limit) const;
  /// After a full check: the positions (local, ghosts included) and its longest edge.
  void RecordTearCheck(const DistributedLattice &lattice, const PetscScalar *x, double longest);

  bool active_ = false;
  std::vector<Scene::Removal> removals_;
  std::vector<char> removal_done_;
  std::vector<Blade> blades_;
  double tear_strain_ = 0;
  bool tear_most_strained_ = false; ///< static: one face (the most strained) per equilibrium
  // The last full check for tears on this rank (TearsExcluded): the positions then, its longest
  // edge, and whether it holds for the current system (ForgetTearCheck at every change).
  std::vector<double> tear_checked_positions_;
  double tear_checked_longest_ = 0;
  bool tear_check_recorded_ = false;
  TopologyCounts counts_;
};

} // namespace mss
