// A scene: everything a run reads from the PETSc options database (a YAML scene file whose
// nested keys become option prefixes, overridden by the command line). The option names are
// the interface that scripts and users rely on; see README.md for the list.
#pragma once

#include "common/problem_kinds.hpp"
#include "lattice/faces.hpp"
#include "lattice/lattice.hpp"
#include "model/material.hpp"
#include "model/tool_description.hpp"

#include "common/petsc_compat.hpp"

#include <Eigen/Dense>

#include <array>
#include <string>
#include <vector>

namespace mss {

struct Scene {
  std::string file; ///< the scene file, or empty
  // lattice
  std::array<GlobalId, 3> cells = {5, 5, 5};
  double spacing = 0.01;
  LatticeShape shape = LatticeShape::box;
  std::string mask_file;
  std::string labels_file; ///< lattice_labels: a label map (io/label_image.hpp)
  // model
  Material material; ///< material_*: every cell's, or the default of each label's
  /// material_label_L_*: the labels given materials of their own, increasing, each complete (the
  /// values not given are material_*'s); `given` lists the options the label set itself.
  struct LabelMaterial {
    CellLabel label = 1;
    Material material;
  };
  std::vector<LabelMaterial> label_materials;
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();
  std::array<FaceCondition, face_count> faces;
  double damping_mass = 0, damping_stiffness = 0;
  std::vector<ToolDescription> tools; ///< rigid tools touching the body (io/tool_options.cpp)
  // topology changes (io/topology_options.cpp)
  /// A region whose cells are removed at a time: `remove_NAME_*`.
  struct Removal {
    std::string name;
    double time = 0;
    ToolShape region; ///< sphere (radius) or box (half_extents)
    Eigen::Vector3d center = Eigen::Vector3d::Zero();
  };
  std::vector<Removal> removals;
  double tear_strain = 0;        ///< material_tear_strain: 0 for no tearing
  bool topology_in_place = true; ///< topology_in_place: separations applied in place where possible
  bool ChangesTopology() const;
  // initial state: x = X0 + diag(initial_stretch) X0, v = initial_velocity (dynamic)
  Eigen::Vector3d initial_stretch = Eigen::Vector3d::Zero();
  Eigen::Vector3d initial_velocity = Eigen::Vector3d::Zero();
  // problem and solvers
  ProblemKind problem = ProblemKind::dynamic;
  PetscInt load_steps = 1;   ///< static: number of load increments
  PetscInt load_retries = 6; ///< static: halvings of a load increment that does not converge
  bool force_dt = false;     ///< explicit: accept a dt above the estimated stable limit
  JacobianKind jacobian = JacobianKind::automatic;
  LinearSolverKind linear_solver = LinearSolverKind::automatic;
  PetscInt partition_max_blocks = 100000;
  // output
  std::string output_dir = "output";
  double output_interval = 0;
  bool output_overwrite = false;
  double progress_interval = 5;   ///< seconds of wall time between progress lines; 0: none
  double checkpoint_interval = 0; ///< simulated seconds between checkpoints; 0: none
  PetscInt checkpoint_keep = 2;   ///< newest checkpoints kept
  bool realtime = false;          ///< dynamic: simulated time paced to the wall clock

  bool HasDamping() const { return damping_mass != 0 || damping_stiffness != 0; }
  bool HasConstraints() const;
};

/// Reads the scene from the options database (after the scene file has been inserted).
/// Invalid values raise PETSC_ERR_USER_INPUT with a message naming the option.
PetscErrorCode ReadScene(MPI_Comm comm, Scene &scene);

/// Reads the per-label materials `material_label_L_*` (io/label_options.cpp), after material_*.
PetscErrorCode ReadLabelMaterialOptions(PetscOptionItems *PetscOptionsObject, MPI_Comm comm, Scene &scene);

/// The material of each label of the lattice, in the order of lattice.Labels(): its own or
/// material_*. An input error when some labels have materials of their own and a label present
/// has none; a warning line on stderr for a material whose label the lattice lacks.
PetscErrorCode ResolveLabelMaterials(MPI_Comm comm, const Scene &scene, const Lattice &lattice,
                                     std::vector<Material> &materials);

/// Reads the tools (`tools`, `tool_NAME_*`) and `realtime`, after the problem kind.
PetscErrorCode ReadToolOptions(PetscOptionItems *PetscOptionsObject, MPI_Comm comm, Scene &scene);

/// Reads the resections (`removes`, `remove_NAME_*`) and `material_tear_strain`.
PetscErrorCode ReadTopologyOptions(PetscOptionItems *PetscOptionsObject, MPI_Comm comm, Scene &scene);

/// Inserts a YAML scene file into the options database; a missing or unreadable file is an
/// input error naming it.
PetscErrorCode InsertSceneFile(MPI_Comm comm, const std::string &file);

/// Fails with an input error naming the first option that nothing has read (a misspelt or
/// unknown option). Options PETSc reads only when a solver is first used (multigrid levels,
/// sub-solvers) are not checked here when `skip_lazy` is set.
PetscErrorCode CheckUnusedOptions(MPI_Comm comm, bool skip_lazy);

/// After a run: warns on stderr about an option that nothing read, the lazily read ones included.
PetscErrorCode WarnUnusedOptions(MPI_Comm comm);

} // namespace mss
