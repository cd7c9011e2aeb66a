// A scene: everything a run reads from the PETSc options database (a YAML scene file whose
// nested keys become option prefixes, overridden by the command line). The option names are
// the interface that scripts and users rely on; see README.md for the list.
#pragma once

#include "lattice/lattice.hpp"
#include "model/material.hpp"

#include "common/petsc_compat.hpp"

#include <Eigen/Dense>

#include <array>
#include <string>

namespace mss {

/// The six faces of the bounding box, in this order.
enum Face { face_x0 = 0, face_x1, face_y0, face_y1, face_z0, face_z1, face_count };
const char *FaceName(int face);
/// Axis normal to a face (0, 1, 2) and whether it is the high side.
inline int FaceAxis(int face) {
  return face / 2;
}
inline bool FaceIsHigh(int face) {
  return face % 2 == 1;
}

/// What a face does. free: nothing; fixed: u = 0; roller: normal displacement prescribed,
/// tangential motion free; plate: the whole displacement vector prescribed.
enum class FaceKind { free, fixed, roller, plate };
const char *FaceKindName(FaceKind kind);

struct FaceCondition {
  FaceKind kind = FaceKind::free;
  Eigen::Vector3d displacement = Eigen::Vector3d::Zero(); ///< prescribed displacement (metres)
  double ramp = 0; ///< seconds (dynamic) over which the displacement grows from 0; 0: at once
};

enum class ProblemKind { dynamic, statics };
/// Newton matrix of the implicit solvers: the exact Hessian, its positive semidefinite part, or
/// auto (exact with a direct factorization, positive semidefinite with iterative solvers).
enum class JacobianKind { automatic, exact, positive };

/// Linear solver of the implicit solvers (before -ksp_type/-pc_type): auto (MUMPS LU on small
/// lattices, else the cell multigrid at nu above cell_multigrid_poisson_ratio or GAMG), or one of them.
enum class LinearSolverKind { automatic, direct, gamg, cell_multigrid };

struct Scene {
  std::string file; ///< the scene file, or empty
  // lattice
  std::array<GlobalId, 3> cells = {5, 5, 5};
  double spacing = 0.01;
  LatticeShape shape = LatticeShape::box;
  std::string mask_file;
  // model
  Material material;
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();
  std::array<FaceCondition, face_count> faces;
  double damping_mass = 0, damping_stiffness = 0;
  // initial state: x = X0 + diag(initial_stretch) X0, v = initial_velocity (dynamic)
  Eigen::Vector3d initial_stretch = Eigen::Vector3d::Zero();
  Eigen::Vector3d initial_velocity = Eigen::Vector3d::Zero();
  // problem and solvers
  ProblemKind problem = ProblemKind::dynamic;
  PetscInt load_steps = 1;          ///< static: number of load increments
  PetscInt load_retries = 6;        ///< static: halvings of a load increment that does not converge
  PetscBool force_dt = PETSC_FALSE; ///< explicit: accept a dt above the estimated stable limit
  JacobianKind jacobian = JacobianKind::automatic;
  LinearSolverKind linear_solver = LinearSolverKind::automatic;
  PetscInt partition_max_blocks = 100000;
  // output
  std::string output_dir = "output";
  double output_interval = 0;
  PetscBool output_overwrite = PETSC_FALSE;
  double progress_interval = 5;     ///< seconds of wall time between progress lines; 0: none
  double checkpoint_interval = 0;   ///< simulated seconds between checkpoints; 0: none
  PetscInt checkpoint_keep = 2;     ///< newest checkpoints kept
  double checkpoint_test_pause = 0; ///< testing only: seconds to sleep in the middle of each write

  bool HasDamping() const { return damping_mass != 0 || damping_stiffness != 0; }
  bool HasConstraints() const;
};

/// Reads the scene from the options database (after the scene file has been inserted).
/// Invalid values raise PETSC_ERR_USER_INPUT with a message naming the option.
PetscErrorCode ReadScene(MPI_Comm comm, Scene &scene);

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
