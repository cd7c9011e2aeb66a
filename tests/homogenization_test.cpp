// Homogenization: a block under small-strain uniaxial stress (rollers on x0, y0, z0, a slip
// plate on z1 moved by a strain of 1e-4) is an exact affine equilibrium of the lattice, so the
// consistent calibration must return the target E and nu within 1e-3 relative for every nu. The
// paper's calibration must return its own effective values (docs/model.md): springs built with
// Es = E give lambda = mu = 2E/5, and its volume energy kappa/2 (V - V0)^2 adds kappa V0 / (1 m^3)
// to lambda, within 3e-3 relative (the O(strain) nonlinearity grows where lambda is small).
#include "common/errors.hpp"
#include "simulation/simulation.hpp"

#include <cmath>

using namespace mss;

struct Effective {
  double young_modulus, poisson_ratio;
};

/// The paper calibration's effective moduli at spacing h (metres).
static Effective PaperEffective(double young_modulus, double nu, double spacing) {
  const double kappa = young_modulus * (4 * nu - 1) / (2 * (1 + nu) * (1 - 2 * nu));
  const double mu = 0.4 * young_modulus, lambda = mu + kappa * spacing * spacing * spacing;
  return {mu * (3 * lambda + 2 * mu) / (lambda + mu), lambda / (2 * (lambda + mu))};
}

static bool Near(double measured, double expected, double tolerance) {
  return std::abs(measured - expected) <= tolerance * std::abs(expected);
}

static PetscErrorCode MeasureEffective(const Scene &base, double nu, Calibration calibration, double spacing,
                                       Effective &effective) {
  PetscFunctionBeginUser;
  Scene scene = base;
  scene.spacing = spacing;
  scene.material.poisson_ratio = nu;
  scene.material.calibration = calibration;
  const double strain = 1e-4;
  const double length[3] = {scene.cells[0] * scene.spacing, scene.cells[1] * scene.spacing,
                            scene.cells[2] * scene.spacing};
  for (int face : {face_x0, face_y0, face_z0, face_z1})
    scene.faces[face].kind = FaceKind::roller;
  scene.faces[face_z1].displacement = Eigen::Vector3d(0, 0, strain * length[2]);
  Simulation simulation;
  PetscCall(simulation.Setup(PETSC_COMM_WORLD, scene));
  PetscCall(simulation.Run());
  PetscCall(simulation.Finish());
  const RunSummary &summary = simulation.Summary();
  PetscCheck(simulation.Succeeded(), PETSC_COMM_WORLD, PETSC_ERR_NOT_CONVERGED, "static solve failed: %s",
             summary.status.c_str());
  const double stress = summary.faces[face_z1].reaction.z() / (length[0] * length[1]);
  const double lateral = summary.faces[face_x1].mean_displacement.x() / length[0];
  const double axial = summary.faces[face_z1].mean_displacement.z() / length[2];
  effective.young_modulus = stress / axial;
  effective.poisson_ratio = -lateral / axial;
  PetscFunctionReturn(PETSC_SUCCESS);
}

static PetscErrorCode RunTest(int &failures) {
  PetscFunctionBeginUser;
  Scene scene;
  scene.problem = ProblemKind::statics;
  scene.cells = {3, 4, 5};
  scene.spacing = 0.01;
  scene.material.young_modulus = 20e3;
  scene.output_overwrite = PETSC_TRUE;
  char directory[PETSC_MAX_PATH_LEN] = "homogenization-output";
  PetscCall(PetscOptionsGetString(nullptr, nullptr, "-output_dir", directory, sizeof(directory), nullptr));
  scene.output_dir = directory;
  scene.progress_interval = 0;
  failures = 0;
  // The paper's volume energy kappa/2 (V - V0)^2 lacks the 1/V0 factor, so its effect depends on
  // the spacing: it matches the consistent form's scaling only at h = 1 m.
  PetscCall(
      PetscPrintf(PETSC_COMM_WORLD,
                  "effective moduli, h = 0.01 m (paper calibration also at h = 1 m)\n%8s | %12s %12s | %14s "
                  "%14s | %14s %14s | %s\n",
                  "nu", "E_eff/E", "nu_eff/nu", "paper(1m) E/E", "paper(1m) nu/nu", "paper(1cm) E/E",
                  "paper(1cm) nu/nu", "both as expected"));
  for (double nu : {0.05, 0.25, 0.3, 0.45, 0.4999}) {
    Effective consistent, paper, paper_centimetre;
    PetscCall(MeasureEffective(scene, nu, Calibration::consistent, 0.01, consistent));
    PetscCall(MeasureEffective(scene, nu, Calibration::paper, 1.0, paper));
    PetscCall(MeasureEffective(scene, nu, Calibration::paper, 0.01, paper_centimetre));
    const double young_error = std::abs(consistent.young_modulus / scene.material.young_modulus - 1);
    const double poisson_error = std::abs(consistent.poisson_ratio / nu - 1);
    const double young = scene.material.young_modulus;
    const Effective paper_expected = PaperEffective(young, nu, 1.0),
                    paper_centimetre_expected = PaperEffective(young, nu, 0.01);
    const bool paper_ok =
        Near(paper.young_modulus, paper_expected.young_modulus, 3e-3) &&
        Near(paper.poisson_ratio, paper_expected.poisson_ratio, 3e-3) &&
        Near(paper_centimetre.young_modulus, paper_centimetre_expected.young_modulus, 3e-3) &&
        Near(paper_centimetre.poisson_ratio, paper_centimetre_expected.poisson_ratio, 3e-3);
    const bool ok = young_error < 1e-3 && poisson_error < 1e-3 && paper_ok;
    failures += !ok;
    PetscCall(PetscPrintf(PETSC_COMM_WORLD, "%8.4f | %12.6f %12.6f | %14.6f %14.6f | %14.6f %14.6f | %s\n",
                          nu, consistent.young_modulus / young, consistent.poisson_ratio / nu,
                          paper.young_modulus / young, paper.poisson_ratio / nu,
                          paper_centimetre.young_modulus / young, paper_centimetre.poisson_ratio / nu,
                          ok ? "yes" : "NO"));
  }
  PetscCall(PetscPrintf(PETSC_COMM_WORLD, "%s\n", failures ? "FAILED" : "PASSED"));
  PetscFunctionReturn(PETSC_SUCCESS);
}

int main(int argc, char **argv) {
  int failures = 1;
  PetscCall(PetscInitialize(&argc, &argv, nullptr, "homogenization test"));
  PetscCall(RunTest(failures));
  PetscCall(PetscFinalize());
  return failures ? 1 : 0;
}
