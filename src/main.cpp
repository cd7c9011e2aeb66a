// mss: the hybrid 3D cubic mass-spring simulator.
//   mpirun -n 4 build/mss run SCENE.yaml [-key value ...]
// 1. read the scene (YAML options file, overridden by the command line),
// 2. build the METIS-partitioned lattice, the model and the boundary conditions,
// 3. solve the static problem (SNES) or integrate the dynamic one (TS),
// 4. write summary.json and final.h5.
#include "common/errors.hpp"
#include "io/scene.hpp"
#include "simulation/simulation.hpp"

#include <cstring>
#include <vector>

static const char help[] =
    "mss: hybrid 3D cubic mass-spring simulator.\n"
    "Usage: mss run SCENE.yaml [-option value ...]   (mss run SCENE.yaml -help lists options)\n";

static int command_argc;
static char **command_argv;

static PetscErrorCode RunScene(const char *scene_file, int *exit_code) {
  PetscFunctionBeginUser;
  mss::Scene scene;
  if (scene_file) {
    PetscCall(mss::InsertSceneFile(PETSC_COMM_WORLD, scene_file));
    scene.file = scene_file;
    PetscCall(PetscOptionsInsert(nullptr, &command_argc, &command_argv, nullptr));
  }
  PetscCall(mss::ReadScene(PETSC_COMM_WORLD, scene));
  PetscBool help_requested;
  PetscCall(PetscOptionsHasHelp(nullptr, &help_requested));
  if (help_requested) PetscFunctionReturn(PETSC_SUCCESS);
  mss::Simulation simulation;
  PetscCall(simulation.Setup(PETSC_COMM_WORLD, scene));
  PetscCall(simulation.Run());
  PetscCall(simulation.Finish());
  const mss::RunSummary &summary = simulation.Summary();
  PetscCall(simulation.Print("mss: %s: t = %g, %d steps, %.3f s (loop %.3f s), volume %.9g -> %.9g\n",
                             summary.status.c_str(), summary.time, (int)summary.steps, summary.wall_seconds,
                             summary.loop_seconds, summary.volume_initial, summary.volume_final));
  *exit_code = simulation.Succeeded() ? mss::exit_success : mss::exit_run_failed;
  if (!simulation.Succeeded())
    PetscCall(PetscFPrintf(PETSC_COMM_WORLD, PETSC_STDERR,
                           "mss: run failed: %s (summary in %s/summary.json)\n", summary.status.c_str(),
                           scene.output_dir.c_str()));
  PetscFunctionReturn(PETSC_SUCCESS);
}

int main(int argc, char **argv) {
  if (argc < 2 || std::strcmp(argv[1], "run") != 0) {
    std::fprintf(stderr, "%s", argc < 2 ? help : "mss: error: unknown command (the command is 'run')\n");
    if (argc >= 2) std::fprintf(stderr, "%s", help);
    return mss::exit_input_error;
  }
  const char *scene_file = argc > 2 && argv[2][0] != '-' ? argv[2] : nullptr;
  std::vector<char *> arguments = {argv[0]};
  for (int a = scene_file ? 3 : 2; a < argc; ++a)
    arguments.push_back(argv[a]);
  int petsc_argc = (int)arguments.size();
  arguments.push_back(nullptr);
  char **petsc_argv = arguments.data();
  PetscCall(PetscInitialize(&petsc_argc, &petsc_argv, nullptr, help));
  PetscCall(mss::InstallErrorHandler());
  int exit_code = mss::exit_success;
  // The scene file first, then the command line again so that it wins.
  command_argc = petsc_argc;
  command_argv = petsc_argv;
  PetscErrorCode error = RunScene(scene_file, &exit_code);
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
