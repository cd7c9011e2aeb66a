// mss: the hybrid 3D cubic mass-spring simulator.
//   mpirun -n 4 build/mss run SCENE.yaml [-key value ...]
//   mpirun -n 2 build/mss restart DIR/checkpoint-00001000.h5 [-key value ...]
// 1. read the scene (YAML options file, overridden by the command line),
// 2. build the METIS-partitioned lattice, the model and the boundary conditions,
// 3. solve the static problem (SNES) or integrate the dynamic one (TS),
// 4. write summary.json and final.h5.
#include "common/errors.hpp"
#include "common/signals.hpp"
#include "io/checkpoint.hpp"
#include "io/scene.hpp"
#include "simulation/option_help.hpp"
#include "simulation/simulation.hpp"

#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

static int command_argc;
static char **command_argv;

static const char help[] =
    "mss: hybrid 3D cubic mass-spring simulator.\n"
    "Usage: mss run SCENE.yaml [-option value ...]   (mss run SCENE.yaml -help lists options)\n"
    "       mss restart CHECKPOINT.h5 [-option value ...]\n";

// Options that change the physics cannot change on restart (lattice_mask may move: the
// particle ids in the checkpoint are checked against the lattice anyway).
static bool ChangesPhysics(const std::string &name) {
  for (const char *prefix :
       {"lattice_", "material_", "gravity", "bc_", "damping_", "initial_", "problem", "remove"})
    if (name.rfind(prefix, 0) == 0) return name != "lattice_mask";
  return false;
}

static bool LooksLikeValue(const char *text) {
  if (text[0] != '-') return true;
  char *end;
  std::strtod(text, &end);
  return end != text;
}

// Two option values are the same when their texts are, or when both are numbers (lists of them)
// of the same values: 4e5 and 400000.
static bool SameValue(const std::string &a, const std::string &b) {
  if (a == b) return true;
  const char *p = a.c_str(), *q = b.c_str();
  while (*p && *q) {
    char *end_p, *end_q;
    const double x = std::strtod(p, &end_p), y = std::strtod(q, &end_q);
    if (end_p == p || end_q == q || x != y) return false;
    p = end_p, q = end_q;
    if (*p != *q || (*p && *p != ',')) return false;
    if (*p) ++p, ++q;
  }
  return !*p && !*q;
}

static PetscErrorCode CheckRestartOptions(const mss::CheckpointHeader &header, const char *checkpoint) {
  PetscOptions saved;
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsCreate(&saved));
  PetscCall(PetscOptionsInsertString(saved, header.options.c_str()));
  std::string refused;
  for (int a = 1; a < command_argc && refused.empty(); ++a) {
    if (command_argv[a][0] != '-' || LooksLikeValue(command_argv[a])) continue;
    const std::string name = command_argv[a] + 1;
    if (!ChangesPhysics(name)) continue;
    const std::string value =
        a + 1 < command_argc && LooksLikeValue(command_argv[a + 1]) ? command_argv[a + 1] : "";
    char stored[PETSC_MAX_PATH_LEN] = "";
    PetscBool present;
    PetscCall(PetscOptionsGetString(saved, nullptr, command_argv[a], stored, sizeof(stored), &present));
    if (!present || !SameValue(value, stored)) refused = name;
  }
  PetscCall(PetscOptionsDestroy(&saved));
  PetscCheck(
      refused.empty(), PETSC_COMM_WORLD, PETSC_ERR_USER_INPUT,
      "option '%s' changes the physics and cannot change on restart from '%s': start a new run with mss run "
      "instead",
      refused.c_str(), checkpoint);
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Runs a scene, or continues a run from a checkpoint, and writes its results.
static PetscErrorCode RunSimulation(const char *scene_file, const char *checkpoint, int *exit_code) {
  PetscFunctionBeginUser;
  mss::Scene scene;
  mss::CheckpointHeader header;
  if (checkpoint) {
    // The run's own options first, then the command line again so that it wins.
    PetscCall(mss::ReadCheckpointHeader(PETSC_COMM_WORLD, checkpoint, header));
    PetscCall(CheckRestartOptions(header, checkpoint));
    PetscCall(PetscOptionsInsertString(nullptr, header.options.c_str()));
    // continue with the step size the run had reached (adaptive runs change it), unless given anew
    char dt[32];
    std::snprintf(dt, sizeof(dt), "%.17g", header.dt);
    PetscCall(PetscOptionsSetValue(nullptr, "-ts_dt", dt));
    // continue in the checkpoint's own directory unless told otherwise (the stored output_dir may
    // be relative to where the run was started)
    const std::string path = checkpoint, directory = path.find('/') == std::string::npos
                                                         ? std::string(".")
                                                         : path.substr(0, path.find_last_of('/'));
    PetscCall(PetscOptionsSetValue(nullptr, "-output_dir", directory.empty() ? "/" : directory.c_str()));
    PetscCall(PetscOptionsInsert(nullptr, &command_argc, &command_argv, nullptr));
  } else if (scene_file) {
    // The scene file first, then the command line again so that it wins.
    PetscCall(mss::InsertSceneFile(PETSC_COMM_WORLD, scene_file));
    scene.file = scene_file;
    PetscCall(PetscOptionsInsert(nullptr, &command_argc, &command_argv, nullptr));
  }
  PetscCall(mss::ReadScene(PETSC_COMM_WORLD, scene));
  PetscBool help_requested;
  PetscCall(PetscOptionsHasHelp(nullptr, &help_requested));
  if (help_requested) {
    PetscCall(mss::PrintSolverOptionHelp(PETSC_COMM_WORLD));
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  mss::Simulation simulation;
  if (checkpoint) simulation.SetRestart(checkpoint, header);
  PetscCall(simulation.Setup(PETSC_COMM_WORLD, scene));
  PetscCall(simulation.Run());
  PetscCall(simulation.Finish());
  PetscCall(mss::WarnUnusedOptions(PETSC_COMM_WORLD));
  const mss::RunSummary &summary = simulation.Summary();
  PetscCall(simulation.Print("mss: %s: t = %g, %d steps, %.3f s (loop %.3f s), volume %.9g -> %.9g\n",
                             summary.status.c_str(), summary.time, (int)summary.steps, summary.wall_seconds,
                             summary.loop_seconds, summary.volume_initial, summary.volume_final));
  const bool interrupted = summary.status.rfind("interrupted", 0) == 0;
  *exit_code = simulation.Succeeded() ? mss::exit_success
               : interrupted          ? mss::exit_interrupted
                                      : mss::exit_run_failed;
  if (!simulation.Succeeded())
    PetscCall(PetscFPrintf(PETSC_COMM_WORLD, PETSC_STDERR, "mss: %s: %s (summary in %s/summary.json)\n",
                           interrupted ? "stopped" : "run failed", summary.status.c_str(),
                           scene.output_dir.c_str()));
  PetscFunctionReturn(PETSC_SUCCESS);
}

int main(int argc, char **argv) {
  const bool run = argc >= 2 && !std::strcmp(argv[1], "run"),
             restart = argc >= 2 && !std::strcmp(argv[1], "restart");
  if (!run && !restart) {
    std::fprintf(stderr, "%s",
                 argc < 2 ? help : "mss: error: unknown command (the commands are 'run' and 'restart')\n");
    if (argc >= 2) std::fprintf(stderr, "%s", help);
    return mss::exit_input_error;
  }
  const char *file = argc > 2 && argv[2][0] != '-' ? argv[2] : nullptr;
  if (restart && !file) {
    std::fprintf(stderr,
                 "mss: error: restart needs a checkpoint file: mss restart DIR/checkpoint-NNNNNNNN.h5\n");
    return mss::exit_input_error;
  }
  std::vector<char *> arguments = {argv[0]};
  for (int a = file ? 3 : 2; a < argc; ++a)
    arguments.push_back(argv[a]);
  int petsc_argc = (int)arguments.size();
  arguments.push_back(nullptr);
  char **petsc_argv = arguments.data();
  PetscCall(PetscInitialize(&petsc_argc, &petsc_argv, nullptr, help));
  PetscCall(mss::InstallErrorHandler());
  mss::InstallStopSignalHandlers();
  command_argc = petsc_argc;
  command_argv = petsc_argv;
  int exit_code = mss::exit_success;
  PetscErrorCode error = RunSimulation(run ? file : nullptr, restart ? file : nullptr, &exit_code);
  if (error) {
    PetscMPIInt rank;
    MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
    const bool input = mss::IsInputError(mss::FirstErrorCode());
    if (!input || rank == 0) std::fprintf(stderr, "mss: error: %s\n", mss::FirstErrorMessage().c_str());
    if (!input) MPI_Abort(PETSC_COMM_WORLD, mss::exit_internal_error);
    exit_code = mss::exit_input_error;
  }
  PetscFinalize();
  return exit_code;
}
