// Scene options: reading, defaults and validation.
#include "io/scene.hpp"

#include "common/options.hpp"
#include "io/label_image.hpp"
#include "io/scene_file.hpp"

#include <petscviewer.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <type_traits>

namespace mss {

bool Scene::HasConstraints() const {
  for (const FaceCondition &face : faces)
    if (face.kind != FaceKind::free) return true;
  return false;
}

PetscErrorCode InsertSceneFile(MPI_Comm comm, const std::string &file) {
  PetscMPIInt rank;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  std::string problem = rank == 0 ? SceneFileProblem(file) : std::string();
  int length = (int)problem.size();
  PetscCallMPI(MPI_Bcast(&length, 1, MPI_INT, 0, comm));
  problem.resize((size_t)length);
  PetscCallMPI(MPI_Bcast(problem.data(), length, MPI_CHAR, 0, comm));
  PetscCheck(problem.empty(), comm, PETSC_ERR_USER_INPUT, "%s", problem.c_str());
  PetscCall(PetscOptionsInsertFileYAML(comm, nullptr, file.c_str(), PETSC_TRUE));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Options of the lattice: cells, spacing, shape or mask.
// value must be finite and >= 0 (> 0 when positive).
static PetscErrorCode CheckRange(MPI_Comm comm, const char *name, double value, bool positive) {
  PetscFunctionBeginUser;
  PetscCheck(std::isfinite(value) && (positive ? value > 0 : value >= 0), comm, PETSC_ERR_USER_INPUT,
             "%s = %s is invalid: it must be a finite number %s 0", name, ValueText(value).c_str(),
             positive ? ">" : ">=");
  PetscFunctionReturn(PETSC_SUCCESS);
}

static PetscErrorCode ReadLatticeOptions(PetscOptionItems *PetscOptionsObject, MPI_Comm comm, Scene &scene) {
  char text[PETSC_MAX_PATH_LEN];
  PetscBool set;
  PetscFunctionBeginUser;
  // read as numbers, so that a fourth component or a value beyond the integers is named, not wrapped
  PetscReal cells[4] = {(PetscReal)scene.cells[0], (PetscReal)scene.cells[1], (PetscReal)scene.cells[2], 0};
  PetscInt count = 4;
  PetscCall(PetscOptionsRealArray("-lattice_cells", "cells of the bounding box nx,ny,nz", nullptr, cells,
                                  &count, &set));
  PetscCheck(!set || count == 3, comm, PETSC_ERR_USER_INPUT,
             "lattice_cells needs three integers nx,ny,nz (got %d numbers)", (int)count);
  for (int d = 0; d < 3; ++d) {
    PetscCheck(cells[d] >= 1 && cells[d] <= 1e9 && cells[d] == std::floor(cells[d]), comm,
               PETSC_ERR_USER_INPUT,
               "lattice_cells = %s,%s,%s is invalid: each must be a whole number from 1 to 1e9",
               ValueText(cells[0]).c_str(), ValueText(cells[1]).c_str(), ValueText(cells[2]).c_str());
    scene.cells[d] = (GlobalId)cells[d];
  }
  PetscBool spacing_given = PETSC_FALSE;
  PetscCall(PetscOptionsReal("-lattice_spacing", "cell edge length h (m)", nullptr, scene.spacing,
                             &scene.spacing, &spacing_given));
  const char *shapes[] = {"box", "sphere", "cylinder", "ellipsoid", "LatticeShape", "", nullptr};
  PetscCall(ReadEnumOption(PetscOptionsObject, "-lattice_shape", "which cells of the box exist", shapes,
                           scene.shape));
  PetscCall(PetscOptionsString("-lattice_labels",
                               "label map: HDF5 (dataset 'labels', uint8/uint16) or NIfTI (.nii, .nii.gz)",
                               nullptr, "", text, sizeof(text), &set));
  const bool labels_set = set;
  if (labels_set) {
    PetscCheck(scene.shape == LatticeShape::box, comm, PETSC_ERR_USER_INPUT,
               "lattice_shape and lattice_labels are both given: the label map gives the shape, give one");
    scene.labels_file = text, scene.shape = LatticeShape::labels;
  }
  // a NIfTI image brings its own voxel size: lattice_spacing 0 (or none) takes it
  const bool image_spacing =
      labels_set && IsNiftiFileName(scene.labels_file) && (!spacing_given || scene.spacing == 0);
  if (image_spacing) scene.spacing = 0;
  PetscCheck(
      image_spacing || (scene.spacing > 0 && std::isfinite(scene.spacing * scene.spacing * scene.spacing) &&
                        scene.spacing * scene.spacing * scene.spacing > 0 && scene.spacing <= 1e6),
      comm, PETSC_ERR_USER_INPUT,
      "lattice_spacing = %s is invalid: it must be > 0 and at most 1e6 m, with a representable cell volume",
      ValueText(scene.spacing).c_str());
  PetscCall(PetscOptionsString("-lattice_mask", "HDF5 file with a uint8 dataset 'mask' of shape (nx, ny, nz)",
                               nullptr, "", text, sizeof(text), &set));
  if (set) {
    PetscCheck(
        !labels_set, comm, PETSC_ERR_USER_INPUT,
        "lattice_mask and lattice_labels are both given: a mask is a label map with one label, give one");
    scene.mask_file = text, scene.shape = LatticeShape::mask;
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Options of the material.
static PetscErrorCode ReadMaterialOptions(PetscOptionItems *PetscOptionsObject, MPI_Comm comm, Scene &scene) {
  PetscFunctionBeginUser;
  Material &material = scene.material;
  PetscCall(PetscOptionsReal("-material_E", "Young's modulus (Pa)", nullptr, material.young_modulus,
                             &material.young_modulus, nullptr));
  PetscCall(PetscOptionsReal("-material_nu", "Poisson's ratio in ]0, 0.5[", nullptr, material.poisson_ratio,
                             &material.poisson_ratio, nullptr));
  PetscCall(PetscOptionsReal("-material_density", "density (kg/m^3)", nullptr, material.density,
                             &material.density, nullptr));
  PetscCall(PetscOptionsReal("-material_A", "stiffness ratio A = kc/kf > 0", nullptr,
                             material.stiffness_ratio, &material.stiffness_ratio, nullptr));
  const char *calibrations[] = {"consistent", "paper", "Calibration", "", nullptr};
  PetscCall(ReadEnumOption(PetscOptionsObject, "-material_calibration",
                           "consistent (MODEL.md) or paper (as printed)", calibrations,
                           material.calibration));
  PetscCall(ReadSwitchOption(PetscOptionsObject, "-material_volume_correction",
                             "volume-correction forces (false: classical MSS)", material.volume_correction));
  PetscCall(ReadSwitchOption(
      PetscOptionsObject, "-material_face_diagonals",
      "face-diagonal springs (false: edges and inner diagonals only, the paper's classical lattice)",
      material.face_diagonals));
  const std::string material_error = ValidateMaterial(material);
  PetscCheck(material_error.empty(), comm, PETSC_ERR_USER_INPUT, "%s", material_error.c_str());

  PetscCall(ReadVectorOption(PetscOptionsObject, "-gravity", "gravitational acceleration gx,gy,gz (m/s^2)",
                             scene.gravity));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Options of gravity, boundary conditions and damping.
static PetscErrorCode ReadLoadingOptions(PetscOptionItems *PetscOptionsObject, MPI_Comm comm, Scene &scene) {
  PetscFunctionBeginUser;
  const char *kinds[] = {"free", "fixed", "roller", "plate", "FaceKind", "", nullptr};
  for (int face = 0; face < face_count; ++face) {
    FaceCondition &condition = scene.faces[face];
    char name[64];
    std::snprintf(name, sizeof(name), "-bc_%s", FaceName(face));
    PetscCall(
        ReadEnumOption(PetscOptionsObject, name, "boundary condition of the face", kinds, condition.kind));
    std::snprintf(name, sizeof(name), "-bc_%s_displacement", FaceName(face));
    PetscCall(ReadVectorOption(PetscOptionsObject, name,
                               "prescribed displacement (m); a roller uses its normal component",
                               condition.displacement));
    std::snprintf(name, sizeof(name), "-bc_%s_ramp", FaceName(face));
    PetscCall(PetscOptionsReal(name, "time (s) over which the displacement grows linearly from 0", nullptr,
                               condition.ramp, &condition.ramp, nullptr));
    PetscCheck(condition.ramp >= 0 && std::isfinite(condition.ramp), comm, PETSC_ERR_USER_INPUT,
               "%s = %g is invalid: a ramp time must be finite and >= 0", name + 1, condition.ramp);
    PetscCheck(condition.kind != FaceKind::fixed || condition.displacement.squaredNorm() == 0, comm,
               PETSC_ERR_USER_INPUT, "bc_%s is fixed (u = 0) but bc_%s_displacement is not zero: use plate",
               FaceName(face), FaceName(face));
  }
  PetscCall(PetscOptionsReal("-damping_mass", "Rayleigh mass damping a (1/s), C = a M + b K", nullptr,
                             scene.damping_mass, &scene.damping_mass, nullptr));
  PetscCall(PetscOptionsReal("-damping_stiffness", "Rayleigh stiffness damping b (s)", nullptr,
                             scene.damping_stiffness, &scene.damping_stiffness, nullptr));
  PetscCall(CheckRange(comm, "damping_mass", scene.damping_mass, false));
  PetscCall(CheckRange(comm, "damping_stiffness", scene.damping_stiffness, false));
  PetscCheck(scene.damping_mass >= 0 && scene.damping_stiffness >= 0, comm, PETSC_ERR_USER_INPUT,
             "damping_mass = %g and damping_stiffness = %g must both be >= 0", scene.damping_mass,
             scene.damping_stiffness);
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Options of initial state, problem kind, solvers and partition.
static PetscErrorCode ReadProblemOptions(PetscOptionItems *PetscOptionsObject, MPI_Comm comm, Scene &scene) {
  PetscFunctionBeginUser;
  PetscCall(ReadVectorOption(PetscOptionsObject, "-initial_stretch",
                             "initial affine stretch sx,sy,sz: x = (1 + s) X at t = 0",
                             scene.initial_stretch));
  for (int d = 0; d < 3; ++d)
    PetscCheck(scene.initial_stretch[d] > -1, comm, PETSC_ERR_USER_INPUT,
               "initial_stretch must be > -1 in each direction (a stretch of -1 collapses the body)");
  PetscCall(ReadVectorOption(PetscOptionsObject, "-initial_velocity",
                             "initial velocity vx,vy,vz (m/s), dynamic problems", scene.initial_velocity));

  PetscCall(ReadEnumOption(PetscOptionsObject, "-problem", "dynamic (PETSc TS) or static (PETSc SNES)",
                           problem_kind_values, scene.problem));
  PetscCall(PetscOptionsInt("-load_steps", "static: number of load increments", nullptr, scene.load_steps,
                            &scene.load_steps, nullptr));
  PetscCheck(scene.load_steps >= 1, comm, PETSC_ERR_USER_INPUT, "load_steps = %d is invalid: it must be >= 1",
             (int)scene.load_steps);
  PetscCall(PetscOptionsInt("-load_retries", "static: halvings of a failed load increment", nullptr,
                            scene.load_retries, &scene.load_retries, nullptr));
  PetscCheck(scene.load_retries >= 0, comm, PETSC_ERR_USER_INPUT,
             "load_retries = %d is invalid: it must be >= 0", (int)scene.load_retries);
  PetscCall(ReadEnumOption(PetscOptionsObject, "-jacobian",
                           "implicit Newton matrix: exact Hessian, its positive semidefinite part, or auto "
                           "(exact with LU, positive otherwise)",
                           jacobian_kind_values, scene.jacobian));
  PetscCall(
      ReadEnumOption(PetscOptionsObject, "-linear_solver",
                     "implicit linear solver: MUMPS LU, CG + GAMG, CG + the cell multigrid, or auto (by size "
                     "and nu)",
                     linear_solver_kind_values, scene.linear_solver));
  PetscCall(ReadSwitchOption(PetscOptionsObject, "-force_dt",
                             "explicit: run even when dt exceeds the stable estimate", scene.force_dt));
  PetscCall(PetscOptionsInt("-partition_max_blocks", "largest graph handed to METIS (blocks of cells)",
                            nullptr, scene.partition_max_blocks, &scene.partition_max_blocks, nullptr));
  PetscCheck(scene.partition_max_blocks >= 1, comm, PETSC_ERR_USER_INPUT,
             "partition_max_blocks must be >= 1");
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Options of output, checkpoints and progress.
static PetscErrorCode ReadOutputOptions(PetscOptionItems *PetscOptionsObject, MPI_Comm comm, Scene &scene) {
  char text[PETSC_MAX_PATH_LEN];
  PetscFunctionBeginUser;
  PetscBool given;
  PetscCall(PetscOptionsString("-output_dir", "directory for summary.json, final.h5 and frames", nullptr,
                               scene.output_dir.c_str(), text, sizeof(text), &given));
  if (given) scene.output_dir = text;
  PetscCheck(!scene.output_dir.empty(), comm, PETSC_ERR_USER_INPUT, "output_dir must not be empty");
  PetscCall(PetscOptionsReal("-output_interval", "simulated time between frames (0: no frames)", nullptr,
                             scene.output_interval, &scene.output_interval, nullptr));
  PetscCall(CheckRange(comm, "output_interval", scene.output_interval, false));
  PetscCall(ReadSwitchOption(PetscOptionsObject, "-output_overwrite",
                             "replace the results of an earlier run in output_dir", scene.output_overwrite));
  PetscCall(PetscOptionsReal("-checkpoint_interval", "simulated time between checkpoints (0: none)", nullptr,
                             scene.checkpoint_interval, &scene.checkpoint_interval, nullptr));
  PetscCall(CheckRange(comm, "checkpoint_interval", scene.checkpoint_interval, false));
  PetscCall(PetscOptionsInt("-checkpoint_keep", "number of newest checkpoints kept", nullptr,
                            scene.checkpoint_keep, &scene.checkpoint_keep, nullptr));
  PetscCheck(scene.checkpoint_keep >= 1, comm, PETSC_ERR_USER_INPUT, "checkpoint_keep = %d must be >= 1",
             (int)scene.checkpoint_keep);
  PetscCheck(scene.checkpoint_interval == 0 || scene.problem == ProblemKind::dynamic, comm,
             PETSC_ERR_USER_INPUT,
             "checkpoint_interval applies to dynamic problems: set problem dynamic or checkpoint_interval 0");
  PetscCall(PetscOptionsReal("-progress_interval", "wall seconds between progress lines (0: none)", nullptr,
                             scene.progress_interval, &scene.progress_interval, nullptr));
  PetscCall(CheckRange(comm, "progress_interval", scene.progress_interval, false));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode ReadScene(MPI_Comm comm, Scene &scene) {
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "mss scene options", "mss");
  PetscCall(ReadLatticeOptions(PetscOptionsObject, comm, scene));
  PetscCall(ReadMaterialOptions(PetscOptionsObject, comm, scene));
  PetscCall(ReadLabelMaterialOptions(PetscOptionsObject, comm, scene));
  PetscCall(ReadLoadingOptions(PetscOptionsObject, comm, scene));
  PetscCall(ReadProblemOptions(PetscOptionsObject, comm, scene));
  PetscCall(ReadOutputOptions(PetscOptionsObject, comm, scene));
  PetscCall(ReadToolOptions(PetscOptionsObject, comm, scene));
  PetscCall(ReadTopologyOptions(PetscOptionsObject, comm, scene));
  PetscOptionsEnd();
  PetscFunctionReturn(PETSC_SUCCESS);
}

// The first option in the database that nothing has read, or empty.
static PetscErrorCode FirstUnusedOption(bool skip_lazy, std::string &unused) {
  PetscInt count;
  char **names, **values;
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsLeftGet(nullptr, &count, &names, &values));
  unused.clear();
  // PETSc's own run-time options, read outside any SetFromOptions.
  static const char *runtime[] = {"log",
                                  "options_",
                                  "malloc",
                                  "info",
                                  "help",
                                  "history",
                                  "viewer",
                                  "on_error",
                                  "no_signal_handler",
                                  "check_pointer_intensity",
                                  "fp_trap",
                                  "memory_view",
                                  "matptap_via"}; // set by mss itself on several ranks (linear_solver.cpp)
  // Read only when a solver is first set up, or when it solves (the *_converged_reason viewers).
  static const char *lazy[] = {"mg_",
                               "sub_",
                               "fieldsplit_",
                               "mat_mumps_",
                               "mat_cholmod_",
                               "pressure_mat_cholmod_",
                               "pc_gamg_",
                               "pc_mg_",
                               "stiffness_",
                               "redundant_",
                               "ksp_converged_reason",
                               "snes_converged_reason",
                               "ts_adapt_monitor"};
  auto starts_with_any = [](const char *name, const auto &prefixes) {
    for (const char *prefix : prefixes)
      if (std::strncmp(name, prefix, std::strlen(prefix)) == 0) return true;
    return false;
  };
  for (PetscInt n = 0; n < count && unused.empty(); ++n)
    if (!starts_with_any(names[n], runtime) && !(skip_lazy && starts_with_any(names[n], lazy)))
      unused = names[n];
  PetscCall(PetscOptionsLeftRestore(nullptr, &count, &names, &values));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode WarnUnusedOptions(MPI_Comm comm) {
  std::string unused;
  PetscFunctionBeginUser;
  PetscCall(FirstUnusedOption(false, unused));
  if (!unused.empty())
    PetscCall(PetscFPrintf(
        comm, PETSC_STDERR,
        "mss: warning: option '%s' was never used: it is misspelt or does not apply to this run\n",
        unused.c_str()));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode CheckUnusedOptions(MPI_Comm comm, bool skip_lazy) {
  std::string unused;
  PetscFunctionBeginUser;
  PetscCall(FirstUnusedOption(skip_lazy, unused));
  PetscCheck(unused.empty(), comm, PETSC_ERR_USER_INPUT,
             "unknown option '%s': it is misspelt or does not apply to this scene (mss run SCENE -help lists "
             "the options)",
             unused.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
