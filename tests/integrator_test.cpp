// Time integrators on a small oscillating block (a free 3x3x3 block released from a 1 % stretch):
// the measured convergence order of each integrator matches its nominal order, and the undamped
// explicit (velocity Verlet) and Crank-Nicolson runs conserve the total energy to second order
// in dt. Same program at 1, 2 and 4 ranks.
#include "test_support.hpp"

#include <cmath>

using namespace mss;

using Options = std::vector<std::pair<std::string, std::string>>;

struct RunResult {
  std::vector<double> positions;
  double energy = 0;
};

static Scene OscillatingBlock(const std::string &directory) {
  Scene scene;
  scene.cells = {3, 3, 3};
  scene.spacing = 0.01;
  scene.material.young_modulus = 20e3;
  scene.material.poisson_ratio = 0.3;
  scene.initial_stretch = Eigen::Vector3d(0.01, 0.0, -0.005);
  scene.output_dir = directory;
  scene.output_overwrite = PETSC_TRUE;
  scene.progress_interval = 0;
  return scene;
}

static PetscErrorCode Run(const Scene &scene, const Options &options, RunResult &result) {
  PetscFunctionBeginUser;
  PetscCall(SetOptions(options));
  Simulation simulation;
  PetscCall(simulation.Setup(PETSC_COMM_WORLD, scene));
  PetscCall(simulation.Run());
  PetscCall(simulation.Finish());
  PetscCheck(simulation.Succeeded(), PETSC_COMM_WORLD, PETSC_ERR_NOT_CONVERGED, "run failed: %s",
             simulation.Summary().status.c_str());
  PetscCall(GatherNatural(simulation.Lattice(), simulation.Positions(), result.positions));
  result.energy = simulation.Summary().energy_elastic + simulation.Summary().energy_kinetic;
  PetscCall(ClearOptions(options));
  PetscFunctionReturn(PETSC_SUCCESS);
}

static double MaximumDifference(const std::vector<double> &a, const std::vector<double> &b) {
  double difference = 0;
  for (size_t q = 0; q < a.size(); ++q)
    difference = std::max(difference, std::abs(a[q] - b[q]));
  return difference;
}

struct Method {
  const char *name;
  Options options;
  double nominal_order;
  double dt;
  bool check_energy;
};

static PetscErrorCode RunTest(int &failures) {
  PetscFunctionBeginUser;
  char directory[PETSC_MAX_PATH_LEN] = "integrator-output";
  PetscCall(PetscOptionsGetString(nullptr, nullptr, "-output_dir", directory, sizeof(directory), nullptr));
  PetscCall(PetscOptionsClearValue(nullptr, "-output_dir"));
  const Scene scene = OscillatingBlock(directory);
  const std::string final_time = "0.008";
  failures = 0;

  double initial_energy;
  {
    Simulation simulation;
    PetscCall(simulation.Setup(PETSC_COMM_WORLD, scene));
    ModelEnergy energy;
    PetscCall(simulation.Model().ComputeEnergy(simulation.Positions(), energy));
    initial_energy = energy.Elastic();
  }
  RunResult reference;
  PetscCall(Run(scene,
                {{"-ts_type", "rk"},
                 {"-ts_rk_type", "5dp"},
                 {"-ts_adapt_type", "none"},
                 {"-ts_dt", "2e-6"},
                 {"-ts_max_time", final_time}},
                reference));
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "initial energy %.9e J, reference (rk 5dp, dt 2e-6) energy %.9e J\n", initial_energy,
                        reference.energy));

  const std::vector<Method> methods = {
      {"verlet (default)", {{"-ts_type", "verlet"}}, 2, 2e-4, true},
      {"velocity Verlet", {{"-ts_type", "basicsymplectic"}}, 2, 2e-4, true},
      {"rk4", {{"-ts_type", "rk"}, {"-ts_rk_type", "4"}, {"-ts_adapt_type", "none"}}, 4, 4e-4, false},
      {"rk3bs", {{"-ts_type", "rk"}, {"-ts_rk_type", "3bs"}, {"-ts_adapt_type", "none"}}, 3, 4e-4, false},
      {"alpha2", {{"-ts_type", "alpha2"}, {"-ts_adapt_type", "none"}}, 2, 4e-4, false},
      {"crank-nicolson",
       {{"-ts_type", "theta"},
        {"-ts_theta_theta", "0.5"},
        {"-ts_theta_endpoint", ""},
        {"-ts_adapt_type", "none"}},
       2,
       4e-4,
       true},
      {"bdf2", {{"-ts_type", "bdf"}, {"-ts_bdf_order", "2"}, {"-ts_adapt_type", "none"}}, 2, 2e-4, false},
      {"backward euler", {{"-ts_type", "beuler"}, {"-ts_adapt_type", "none"}}, 1, 2e-4, false},
  };
  PetscCall(PetscPrintf(PETSC_COMM_WORLD, "%-16s %10s %12s %12s %12s %8s %8s %12s %8s\n", "method", "dt",
                        "error(dt)", "error(dt/2)", "error(dt/4)", "order", "nominal", "energy err",
                        "e-order"));
  for (const Method &method : methods) {
    double error[3], energy_error[3];
    for (int level = 0; level < 3; ++level) {
      Options options = method.options;
      char dt[32];
      std::snprintf(dt, sizeof(dt), "%.10g", method.dt / (1 << level));
      options.push_back({"-ts_dt", dt});
      options.push_back({"-ts_max_time", final_time});
      RunResult result;
      PetscCall(Run(scene, options, result));
      error[level] = MaximumDifference(result.positions, reference.positions);
      energy_error[level] = std::abs(result.energy - initial_energy) / initial_energy;
    }
    const double order = std::log2(error[1] / error[2]);
    const double energy_order = std::log2(energy_error[1] / energy_error[2]);
    bool ok = std::abs(order - method.nominal_order) < 0.4;
    if (method.check_energy) ok = ok && energy_order > 1.6 && energy_error[2] < 1e-2;
    failures += !ok;
    PetscCall(PetscPrintf(PETSC_COMM_WORLD, "%-16s %10.3g %12.4e %12.4e %12.4e %8.2f %8.0f %12.4e %8.2f %s\n",
                          method.name, method.dt, error[0], error[1], error[2], order, method.nominal_order,
                          energy_error[2], energy_order, ok ? "ok" : "FAILED"));
  }
  PetscCall(PetscPrintf(PETSC_COMM_WORLD, "%s\n", failures ? "FAILED" : "PASSED"));
  PetscFunctionReturn(PETSC_SUCCESS);
}

int main(int argc, char **argv) {
  int failures = 1;
  PetscCall(PetscInitialize(&argc, &argv, nullptr, "integrator order test"));
  PetscCall(RunTest(failures));
  PetscCall(PetscFinalize());
  return failures ? 1 : 0;
}
