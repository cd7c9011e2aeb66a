// Static equilibrium with PETSc SNES (Newton with line search: backtracking on the residual's norm,
// or with tools the critical-point search along the step, F being an energy's gradient) and load
// stepping. Unknowns are
// the particle positions; constrained coordinates have the residual scale (x - x_prescribed) and
// identity rows and columns (times scale) in the Jacobian, so the system stays symmetric. Each
// load increment starts from the linear response of the whole body to the increment (MODEL.md):
// K_ff dx_f = -(r_f + K_fc dx_c) at the last converged state; a failed increment is retried at
// half the size, up to load_retries times.
#include "lattice/components.hpp"
#include "simulation/linear_solver.hpp"
#include "simulation/simulation.hpp"
#include "solvers/cell_multigrid.hpp"

#include <petscsnes.h>

#include <algorithm>

namespace mss {

namespace {

struct StaticContext {
  Simulation *simulation;
  double load = 0;
  Vec work; ///< ghosted copy of the iterate
};

PetscErrorCode StaticResidual(SNES, Vec x, Vec residual, void *context) {
  StaticContext *c = (StaticContext *)context;
  Simulation &s = *c->simulation;
  PetscFunctionBeginUser;
  PetscCall(VecCopy(x, c->work));
  s.System().SetLoad(c->load);
  PetscCall(s.System().ComputeForces(c->work, nullptr, s.Forces()));
  PetscCall(VecAXPBY(residual, -1.0, 0.0, s.Forces()));
  PetscCall(
      s.Conditions().SetConstraintResidual(x, 0.0, c->load, true, s.System().ConstraintScale(), residual));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode StaticJacobian(SNES, Vec x, Mat jacobian, Mat preconditioner, void *context) {
  StaticContext *c = (StaticContext *)context;
  PetscFunctionBeginUser;
  PetscCall(VecCopy(x, c->work));
  c->simulation->System().SetLoad(c->load);
  PetscCall(c->simulation->System().AssembleNewtonMatrix(c->work, 0.0, 0.0, preconditioner));
  if (jacobian != preconditioner) {
    PetscCall(MatAssemblyBegin(jacobian, MAT_FINAL_ASSEMBLY));
    PetscCall(MatAssemblyEnd(jacobian, MAT_FINAL_ASSEMBLY));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

// x = x_previous + d + dx with d the prescribed increment and K_ff dx_f = F_f(x_previous, load) - (K d)_f.
PetscErrorCode Predict(StaticContext &c, SNES snes, Mat stiffness, Vec previous, Vec x) {
  Simulation &s = *c.simulation;
  Vec increment, right_hand_side, correction;
  PetscFunctionBeginUser;
  PetscCall(VecDuplicate(previous, &increment));
  PetscCall(VecDuplicate(previous, &right_hand_side));
  PetscCall(VecDuplicate(previous, &correction));
  PetscCall(VecCopy(previous, x));
  PetscCall(s.Conditions().SetPositions(x, 0.0, c.load, true));
  PetscCall(VecWAXPY(increment, -1.0, previous, x)); // d: non-zero on constrained coordinates only
  s.System().SetLoad(c.load);
  PetscCall(VecCopy(previous, c.work));
  PetscCall(s.System().AssembleStiffness(c.work, stiffness));
  PetscCall(MatMult(stiffness, increment, right_hand_side));
  PetscCall(s.System().ComputeForces(c.work, nullptr, s.Forces()));
  PetscCall(VecAYPX(right_hand_side, -1.0, s.Forces())); // F - K d
  PetscCall(s.Conditions().SetConstrained(right_hand_side, 0.0));
  PetscCall(s.System().ConstrainMatrix(stiffness));
  KSP ksp;
  PetscCall(SNESGetKSP(snes, &ksp));
  PetscCall(KSPSetOperators(ksp, stiffness, stiffness));
  PetscCall(KSPSolve(ksp, right_hand_side, correction));
  KSPConvergedReason reason;
  PetscCall(KSPGetConvergedReason(ksp, &reason));
  if (reason > 0) PetscCall(VecAXPY(x, 1.0, correction));
  PetscCall(VecDestroy(&increment));
  PetscCall(VecDestroy(&right_hand_side));
  PetscCall(VecDestroy(&correction));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// A part of the body that no boundary condition reaches has a singular stiffness: refused
// before solving, naming the part.
PetscErrorCode CheckWellPosed(const Simulation &s) {
  const Scene &scene = s.GetScene();
  PetscFunctionBeginUser;
  const std::vector<LatticePart> parts = FindLatticeParts(s.GlobalLattice());
  for (const LatticePart &part : parts) {
    bool constrained = false;
    for (int face = 0; face < face_count; ++face)
      constrained = constrained || (part.on_face[face] && scene.faces[face].kind != FaceKind::free);
    const auto cell = s.GlobalLattice().CellIndex(part.first_cell);
    PetscCheck(
        constrained, s.Comm(), PETSC_ERR_USER_INPUT,
        "the static problem is ill-posed: a part of the body (%lld of %lld cells, from cell (%lld, %lld, "
        "%lld)) has no boundary condition, so its stiffness is singular; constrain a face it touches "
        "(bc_x0 ... bc_z1) or solve it with problem dynamic",
        (long long)part.cells, (long long)s.Lattice().GlobalCellCount(), (long long)cell[0],
        (long long)cell[1], (long long)cell[2]);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

// What the dynamic monitors check, after each load step: a finite state without inverted cells.
// Empty when the state is sound, else the reason.
PetscErrorCode CheckStaticState(Simulation &s, double load, std::string &failure) {
  PetscReal norm;
  VolumeStatistics volume;
  PetscFunctionBeginUser;
  failure.clear();
  PetscCall(VecNorm(s.Positions(), NORM_INFINITY, &norm));
  PetscCall(s.Model().ComputeVolumeStatistics(s.Positions(), volume));
  const auto cell = s.GlobalLattice().CellIndex(std::max<GlobalId>(volume.minimum_cell, 0));
  char message[512] = "";
  if (PetscIsInfOrNanReal(norm))
    std::snprintf(
        message, sizeof(message),
        "static solve failed: non-finite positions at load %.6g (cell (%lld, %lld, %lld)); increase "
        "load_steps or change -snes_/-ksp_/-pc_ options",
        load, (long long)cell[0], (long long)cell[1], (long long)cell[2]);
  else if (!(volume.minimum_ratio > 0))
    std::snprintf(
        message, sizeof(message),
        "static solve failed: inverted cell at load %.6g, V/V0 = %.4g at cell (%lld, %lld, %lld); the "
        "load inverts the body or the solver stopped short: increase load_steps, reduce the load, or "
        "change -snes_/-ksp_/-pc_ options",
        load, volume.minimum_ratio, (long long)cell[0], (long long)cell[1], (long long)cell[2]);
  failure = message;
  PetscFunctionReturn(PETSC_SUCCESS);
}

// SNES Newton with line search on the static residual, with the simulation's linear solver.
PetscErrorCode CreateStaticSolver(StaticContext &c, Mat stiffness, Vec residual, SNES *snes) {
  Simulation &s = *c.simulation;
  const Scene &scene = s.GetScene();
  KSP ksp;
  PC pc;
  KSPType ksp_type;
  PCType pc_type;
  PetscFunctionBeginUser;
  PetscCall(SNESCreate(s.Comm(), snes));
  PetscCall(SNESSetType(*snes, SNESNEWTONLS));
  PetscCall(SNESSetFunction(*snes, residual, StaticResidual, &c));
  PetscCall(SNESSetJacobian(*snes, stiffness, stiffness, StaticJacobian, &c));
  const double force_scale = scene.material.young_modulus * scene.spacing * scene.spacing;
  PetscCall(SNESSetTolerances(*snes, 1e-12 * force_scale, 1e-10, 1e-14, 50, 100000));
  PetscCall(SNESGetKSP(*snes, &ksp));
  PetscCall(SetDefaultLinearSolver(ksp, s));
  bool touches = false; // a tool that pushes (a blade only cuts)
  for (const ToolDescription &tool : scene.tools)
    touches = touches || !tool.cuts;
  if (touches) { // docs/contact.md: where particles enter contact or start to slide, backtracking
    SNESLineSearch line_search; // on the residual's norm takes steps of 1-10 %
    PetscCall(SNESGetLineSearch(*snes, &line_search));
    PetscCall(SNESLineSearchSetType(line_search, SNESLINESEARCHCP));
  }
  PetscCall(SNESSetFromOptions(*snes));
  PetscCall(CheckUnusedOptions(s.Comm(), true));
  PetscCall(ChooseNewtonMatrix(s, ksp));
  PetscCall(KSPGetType(ksp, &ksp_type));
  PetscCall(KSPGetPC(ksp, &pc));
  PetscCall(PCGetType(pc, &pc_type));
  SNESType snes_type;
  PetscBool newton;
  PetscCall(SNESGetType(*snes, &snes_type));
  PetscCall(PetscObjectTypeCompare((PetscObject)*snes, SNESNEWTONLS, &newton));
  std::string method = std::string("snes ") + snes_type;
  if (newton) { // the line search of -snes_type ksponly and others has no type
    SNESLineSearch line_search;
    SNESLineSearchType line_search_type;
    PetscCall(SNESGetLineSearch(*snes, &line_search));
    PetscCall(SNESLineSearchGetType(line_search, &line_search_type));
    if (line_search_type) method += std::string(" (line search ") + line_search_type + ")";
  }
  s.MutableSummary().integrator = method + ", ksp " + ksp_type + ", pc " + pc_type;
  PetscFunctionReturn(PETSC_SUCCESS);
}

// After a converged load step: the changes due at this load (remove_NAME_time is a load fraction
// here), in place where they can be, else by setting the system up anew. Returns whether the
// topology changed (the equilibrium is then solved again, with a new Newton matrix).
PetscErrorCode ApplyStaticRemovals(Simulation &s, double load, PetscInt step, bool &changed) {
  PetscFunctionBeginUser;
  changed = false;
  if (!s.Topology().Active()) PetscFunctionReturn(PETSC_SUCCESS);
  PetscCall(VecGhostUpdateBegin(s.Positions(), INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecGhostUpdateEnd(s.Positions(), INSERT_VALUES, SCATTER_FORWARD));
  TopologyChange change;
  PetscCall(s.Topology().Detect(s.System(), s.Positions(), load, change));
  if (change.Empty()) PetscFunctionReturn(PETSC_SUCCESS);
  changed = true;
  Vec positions = s.Positions();
  const StateCarrier carrier = {[positions](const DistributedLattice::RemovalUpdate &update) {
                                  return CarryParticleEntries(positions, update.copies, update.dropped);
                                },
                                [positions](const DistributedLattice::SeparationUpdate &update) {
                                  return CarryParticleEntries(positions, update.copies, {});
                                }};
  PetscCall(s.ChangeInPlace(change, load, carrier));
  if (change.Empty()) PetscFunctionReturn(PETSC_SUCCESS);
  std::vector<std::pair<std::string, Vec>> vectors = {{"position", s.Positions()}};
  CheckpointHeader header;
  PetscCall(s.CheckpointState(load, step, 0.0, load, {}, header, vectors));
  PetscCall(s.ChangeTopology(change, header, vectors));
  for (size_t n = 1; n < vectors.size(); ++n)
    PetscCall(VecDestroy(&vectors[n].second));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Load increments from `load` up to the full load; a failed one is retried at half the size. With
// `resolve` the first solve is at `load` itself (the equilibrium after a topology change). Stops
// early with `changed` when a resection changed the topology after a load step.
PetscErrorCode StepLoads(StaticContext &c, SNES snes, Mat stiffness, double &load, bool resolve,
                         bool &changed) {
  Simulation &s = *c.simulation;
  const Scene &scene = s.GetScene();
  RunSummary &summary = s.MutableSummary();
  KSP ksp;
  Vec previous;
  PetscFunctionBeginUser;
  changed = false;
  PetscCall(SNESGetKSP(snes, &ksp));
  PetscCall(VecDuplicate(s.Positions(), &previous));
  double increment = resolve ? 0.0 : 1.0 / scene.load_steps;
  PetscInt retries = 0;
  while (load < 1.0 - 1e-14 || increment == 0) {
    c.load = std::min(1.0, load + increment);
    PetscCall(VecCopy(s.Positions(), previous));
    PetscCall(Predict(c, snes, stiffness, previous, s.Positions()));
    PetscCall(RefreshCellMultigrid(ksp)); // rebuilt at the first Newton iteration of each load step
    PetscCall(SNESSolve(snes, nullptr, s.Positions()));
    SNESConvergedReason reason;
    PetscInt iterations, linear;
    PetscCall(SNESGetConvergedReason(snes, &reason));
    PetscCall(SNESGetIterationNumber(snes, &iterations));
    PetscCall(SNESGetLinearSolveIterations(snes, &linear));
    summary.nonlinear_iterations += iterations;
    summary.linear_iterations += linear;
    std::string failure;
    if (reason > 0) PetscCall(CheckStaticState(s, c.load, failure));
    if (!failure.empty()) {
      summary.status = failure;
      PetscCall(s.Print("mss: %s\n", failure.c_str()));
      break;
    }
    if (reason > 0) {
      if (increment > 0) ++summary.steps;
      load = c.load;
      increment = increment > 0 ? increment : 1.0 / scene.load_steps;
      PetscCall(s.System().Tools().Commit(s.Positions(), load));
      PetscCall(s.Print("mss: load %.4g converged in %d Newton iterations (%s)\n", load, (int)iterations,
                        SNESConvergedReasons[reason]));
      PetscCall(ApplyStaticRemovals(s, load, summary.steps, changed));
      if (changed) break;                                    // the frame comes after the new equilibrium
      PetscCall(s.WriteFrame(load, s.Positions(), nullptr)); // static frames: one per load step
      continue;
    }
    ++summary.rejected_steps;
    PetscCall(VecCopy(previous, s.Positions()));
    if (++retries > scene.load_retries || increment == 0) {
      char message[512];
      std::snprintf(
          message, sizeof(message),
          "static solve failed: the load step from %.6g to %.6g did not converge (%s) after %d halvings; "
          "increase load_steps or change -snes_/-ksp_/-pc_ options",
          load, c.load, SNESConvergedReasons[reason], (int)scene.load_retries);
      summary.status = message;
      PetscCall(s.Print("mss: %s\n", message));
      break;
    }
    increment *= 0.5;
    PetscCall(s.Print("mss: load step to %.4g did not converge (%s): retrying with increment %.4g\n", c.load,
                      SNESConvergedReasons[reason], increment));
  }
  summary.time = load;
  PetscCall(VecDestroy(&previous));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// One segment of a static run: the solver on the current system, load steps until the full load
// or a topology change.
PetscErrorCode SolveSegment(Simulation &s, double &load, bool first, bool &changed) {
  PetscFunctionBeginUser;
  PetscCall(CheckWellPosed(s));
  StaticContext c;
  c.simulation = &s;
  PetscCall(VecDuplicate(s.Positions(), &c.work));
  Mat stiffness;
  Vec residual;
  SNES snes;
  PetscCall(s.System().CreateMatrix(&stiffness));
  PetscCall(VecDuplicate(s.Positions(), &residual));
  PetscCall(CreateStaticSolver(c, stiffness, residual, &snes));
  if (first) PetscCall(s.WriteFrame(0.0, s.Positions(), nullptr));
  PetscCall(StepLoads(c, snes, stiffness, load, !first, changed));
  PetscCall(VecDestroy(&residual));
  PetscCall(VecDestroy(&c.work));
  PetscCall(MatDestroy(&stiffness));
  PetscCall(SNESDestroy(&snes));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace

PetscErrorCode RunStatic(Simulation &s) {
  PetscFunctionBeginUser;
  double load = 0;
  bool changed = true;
  for (bool first = true; changed; first = false)
    PetscCall(SolveSegment(s, load, first, changed));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
