// Dynamic problems with PETSc TS. The driver: choose the formulation from -ts_type, set up the TS
// with the defaults that fit it, attach the monitors, solve to ts_max_time, record the results.
// Explicit runs estimate the stable step before starting and refuse a larger one unless forced.
#include "common/options.hpp"
#include "simulation/formulation.hpp"
#include "model/tool_motion.hpp"
#include "simulation/formulations/verlet_ts.hpp"
#include "simulation/integrator_choice.hpp"
#include "simulation/linear_solver.hpp"
#include "simulation/run_monitors.hpp"
#include "simulation/stable_time_step.hpp"
#include "simulation/topology_events.hpp"
#include "solvers/cell_multigrid.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace mss {

namespace {

/// The state of a dynamic run that the TS callbacks reach through the TS application context.
struct DynamicRun {
  Simulation *simulation = nullptr;
  Formulation *formulation = nullptr;
  std::vector<std::unique_ptr<RunMonitor>> monitors;
  PetscInt check_interval = 20; ///< steps between the state checks
  double final_time = 0;
  bool restore_state = false; ///< restart: hand the integrator its saved state before the first step
  PetscInt step_cap = 0;      ///< fixed steps: the step count that ends the run at ts_max_time (0: none set)
  PetscInt step_limit = 0;    ///< the user's ts_max_steps
  std::string failure;
  bool interrupted = false;
  TopologyChange change; ///< found after the last step: the segment ends for it
};

DynamicRun &RunOf(TS ts) {
  void *context = nullptr;
  TSGetApplicationContext(ts, &context);
  return *(DynamicRun *)context;
}

// Before every step: a fresh cell multigrid for the step's Newton iterations; after a restart,
// hand the integrator the state it had at the checkpoint (after a change in place, the state the
// change carried).
PetscErrorCode PreStep(TS ts) {
  DynamicRun &run = RunOf(ts);
  KSP ksp;
  PetscFunctionBeginUser;
  PetscCall(run.formulation->LinearSolver(ts, &ksp));
  if (ksp) PetscCall(RefreshCellMultigrid(ksp)); // rebuilt once per time step
  if (run.restore_state) PetscCall(run.formulation->RestoreState(ts, run.simulation->Restart()));
  run.restore_state = false;
  PetscCall(run.formulation->RestoreCarriedState(ts)); // after a change in place
  PetscFunctionReturn(PETSC_SUCCESS);
}

// A dynamic run's state through a change in place: the formulation's.
StateCarrier FormulationCarrier(TS ts, Formulation &formulation) {
  return {[ts, &formulation](const DistributedLattice::RemovalUpdate &update) {
            return formulation.ApplyRemoval(ts, update);
          },
          [ts, &formulation](const DistributedLattice::SeparationUpdate &update) {
            return formulation.ApplySeparation(ts, update);
          }};
}

// After every step: the formulation's own update, then the monitors in order; a message stops TSSolve.
PetscErrorCode PostStep(TS ts) {
  DynamicRun &run = RunOf(ts);
  PetscInt step;
  PetscReal time;
  PetscFunctionBeginUser;
  if (!run.failure.empty()) PetscFunctionReturn(PETSC_SUCCESS);
  PetscCall(TSGetStepNumber(ts, &step));
  PetscCall(TSGetTime(ts, &time));
  PetscCall(run.formulation->AfterStep(ts, time));
  // the last step is always checked: its time may fall short of ts_max_time by round-off (a run of
  // fixed steps ends at its step cap)
  PetscReal dt;
  PetscCall(TSGetTimeStep(ts, &dt));
  const bool last = time >= run.final_time - 1e-9 * std::abs(dt) ||
                    (run.step_cap > 0 && step >= run.step_cap) ||
                    (run.step_limit > 0 && step >= run.step_limit);
  StepView view(ts, *run.simulation, *run.formulation, step % run.check_interval == 0 || last);
  for (auto &monitor : run.monitors) {
    PetscCall(monitor->AfterStep(view));
    if (view.message.empty()) continue;
    run.failure = view.message;
    run.interrupted = view.interrupted;
    PetscCall(run.simulation->Print("mss: %s\n", view.message.c_str()));
    PetscCall(TSSetConvergedReason(ts, TS_CONVERGED_USER));
    break;
  }
  if (run.failure.empty() && run.simulation->Topology().Active()) { // last: the step's outputs first
    PetscCall(view.LoadState());
    Vec positions = run.formulation->Positions();
    PetscCall(VecGhostUpdateBegin(positions, INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(VecGhostUpdateEnd(positions, INSERT_VALUES, SCATTER_FORWARD));
    run.simulation->System().MoveTools(time);
    Simulation &s = *run.simulation;
    PetscCall(s.Topology().Detect(s.System(), positions, time, run.change));
    // At a checkpoint's step (written before the step's change) a removal, or a system edited by
    // removals in place, is set up anew: as a restart from that checkpoint does.
    const bool checkpointed = s.CheckpointStep() == step;
    if (!run.change.Empty() && !(checkpointed && (s.RemovedInPlace() || !run.change.removed_cells.empty())))
      PetscCall(s.ChangeInPlace(run.change, time, FormulationCarrier(ts, *run.formulation)));
    run.change.set_up_anew = checkpointed && s.RemovedInPlace() && !last;
    if (!run.change.Empty() || run.change.set_up_anew) // the segment ends: ApplyChange applies it
      PetscCall(TSSetConvergedReason(ts, TS_CONVERGED_USER));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Initial velocities (or the checkpoint's) and the first frame.
PetscErrorCode InitialVelocity(Simulation &s) {
  PetscFunctionBeginUser;
  PetscCall(VecDuplicate(s.Positions(), &s.Velocities()));
  if (s.IsRestart()) {
    PetscCall(VecCopy(s.Restart().Vector("velocity"), s.Velocities()));
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  PetscScalar *v;
  PetscInt n;
  PetscCall(VecGetLocalSize(s.Velocities(), &n));
  PetscCall(VecGetArray(s.Velocities(), &v));
  for (PetscInt q = 0; q < n; ++q)
    v[q] = s.GetScene().initial_velocity[q % 3];
  PetscCall(VecRestoreArray(s.Velocities(), &v));
  PetscCall(s.Conditions().SetVelocities(s.Velocities(), 0.0));
  PetscCall(s.WriteFrame(0.0, s.Positions(), s.Velocities()));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode CreateTS(MPI_Comm comm, const char *type, TS *ts) {
  PetscFunctionBeginUser;
  PetscCall(RegisterVerletTS());
  PetscCall(TSCreate(comm, ts));
  PetscCall(TSSetProblemType(*ts, TS_NONLINEAR));
  PetscCall(TSSetType(*ts, type));
  PetscCall(TSSetMaxTime(*ts, 1.0));
  PetscCall(TSSetMaxSteps(*ts, PETSC_MAX_INT));
  PetscCall(TSSetExactFinalTime(*ts, TS_EXACTFINALTIME_MATCHSTEP));
  PetscCall(TSSetErrorIfStepFails(*ts, PETSC_FALSE));
  PetscCall(TSSetMaxSNESFailures(*ts, 10));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Default step before TSSetFromOptions: a fraction of the stable limit for explicit methods
// (integrator_choice.hpp), ts_max_time / 200 for implicit ones; SNES tolerances of the implicit methods; the
// restart's time and step.
PetscErrorCode SetDefaults(Simulation &s, const Formulation &formulation, double stable_limit, TS ts) {
  const Scene &scene = s.GetScene();
  PetscFunctionBeginUser;
  if (!formulation.IsExplicit()) {
    SNES snes;
    PetscCall(TSGetSNES(ts, &snes));
    const double force_scale = scene.material.young_modulus * scene.spacing * scene.spacing;
    PetscCall(SNESSetTolerances(snes, 1e-10 * force_scale, 1e-10, 1e-14, 50, PETSC_DEFAULT));
  }
  PetscBool dt_given;
  PetscReal dt, max_time = 1.0;
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-ts_dt", &dt, &dt_given));
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-ts_max_time", &max_time, nullptr));
  PetscCheck(!dt_given || (std::isfinite(dt) && dt > 0), s.Comm(), PETSC_ERR_USER_INPUT,
             "ts_dt = %s is invalid: the time step must be a finite number > 0", ValueText(dt).c_str());
  PetscCheck(std::isfinite(max_time) && max_time > 0, s.Comm(), PETSC_ERR_USER_INPUT,
             "ts_max_time = %s is invalid: it must be a finite number > 0", ValueText(max_time).c_str());
  bool friction = false;
  for (const ToolDescription &tool : scene.tools)
    friction = friction || tool.friction > 0;
  const double fraction = !formulation.VolumeTermImplicit() ? verlet_step_fraction
                          : friction                        ? implicit_volume_friction_step_fraction
                                                            : implicit_volume_step_fraction;
  if (!dt_given) dt = formulation.IsExplicit() ? fraction * stable_limit : max_time / 200;
  // a run continuing after a topology change keeps its step (a restart from a file sets ts_dt to
  // the checkpoint's), unless the change made it unstable for an explicit method
  if (!dt_given && s.TopologyChanged() && s.RestartHeader().dt > 0) dt = s.RestartHeader().dt;
  if (s.TopologyChanged() && formulation.IsExplicit() && dt > stable_limit && !s.GetScene().force_dt)
    dt = fraction * stable_limit;
  for (const ToolDescription &tool : scene.tools) // a live input's samples fall on step ends
    if (tool.motion.kind == ToolMotionKind::input && !dt_given) {
      const double interval = 1.0 / tool.motion.input_rate;
      dt = interval / std::ceil(interval / dt * (1 - 1e-12));
    }
  PetscCall(TSSetTimeStep(ts, dt));
  if (s.IsRestart()) {
    PetscCall(TSSetTime(ts, s.RestartHeader().time));
    PetscCall(TSSetStepNumber(ts, s.RestartHeader().step));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

// "rk 3bs", "basicsymplectic velverlet", "alpha2", ...
PetscErrorCode IntegratorName(TS ts, std::string &name) {
  TSType type;
  PetscFunctionBeginUser;
  PetscCall(TSGetType(ts, &type));
  std::string subtype;
  if (!std::strcmp(type, TSRK)) {
    TSRKType rk_type;
    PetscCall(TSRKGetType(ts, &rk_type));
    subtype = rk_type;
  } else if (!std::strcmp(type, TSBASICSYMPLECTIC)) {
    char given_type[64] = TSBASICSYMPLECTICVELVERLET;
    PetscCall(PetscOptionsGetString(nullptr, nullptr, "-ts_basicsymplectic_type", given_type,
                                    sizeof(given_type), nullptr));
    subtype = given_type;
  }
  name = std::string(type) + (subtype.empty() ? "" : " " + subtype);
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Fixed steps: shorten dt slightly so that the run ends exactly at ts_max_time. A restart with
// its checkpoint's step keeps it (fitted already) and counts the steps left; with another step (a
// topology change made the old one unstable) the steps left from the restart time are fitted.
PetscErrorCode FitFixedSteps(DynamicRun &run, TS ts) {
  TSAdapt adapt;
  PetscBool fixed;
  PetscReal dt, max_time, time;
  PetscInt step;
  PetscFunctionBeginUser;
  PetscCall(TSGetTimeStep(ts, &dt));
  PetscCall(TSGetMaxTime(ts, &max_time));
  PetscCall(TSGetTime(ts, &time));
  PetscCall(TSGetStepNumber(ts, &step));
  PetscCall(TSGetAdapt(ts, &adapt));
  PetscCall(PetscObjectTypeCompare((PetscObject)adapt, TSADAPTNONE, &fixed));
  if (!fixed || dt <= 0) PetscFunctionReturn(PETSC_SUCCESS);
  const Simulation &s = *run.simulation;
  const bool restart = s.IsRestart() && time < max_time, same = restart && dt == s.RestartHeader().dt;
  const double span = restart ? max_time - time : max_time, steps = std::ceil(span / dt * (1 - 1e-12));
  if (!same) PetscCall(TSSetTimeStep(ts, span / steps)); // the checkpoint's step is fitted already
  const double cap = restart ? step + steps : steps;
  PetscInt max_steps;
  PetscCall(TSGetMaxSteps(ts, &max_steps));
  if (cap < max_steps) {
    PetscCall(TSSetMaxSteps(ts, (PetscInt)cap));
    run.step_cap = (PetscInt)cap;
    run.step_limit = max_steps;
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Explicit methods: the stable step of this method, as a limit for adaptive steps, and a refusal
// of a larger fixed step unless forced.
PetscErrorCode CheckStableStep(Simulation &s, TS ts, double omega) {
  RunSummary &summary = s.MutableSummary();
  TSType type;
  TSAdapt adapt;
  PetscBool fixed;
  PetscFunctionBeginUser;
  PetscCall(TSGetType(ts, &type));
  const size_t space = summary.integrator.find(' ');
  const std::string subtype = space == std::string::npos ? "" : summary.integrator.substr(space + 1);
  const double limit = ExplicitStabilityBound(type, subtype) / omega;
  summary.stable_dt = limit;
  PetscCall(s.Print("mss: explicit %s: dt = %.4g, estimated stable limit %.4g (omega_max = %.4g rad/s)\n",
                    summary.integrator.c_str(), summary.dt, limit, omega));
  PetscCall(TSGetAdapt(ts, &adapt));
  PetscCall(PetscObjectTypeCompare((PetscObject)adapt, TSADAPTNONE, &fixed));
  if (!fixed && limit > 0) PetscCall(TSAdaptSetStepLimits(adapt, PETSC_DEFAULT, limit));
  PetscCheck(
      s.GetScene().force_dt || (limit > 0 && summary.dt <= limit), s.Comm(), PETSC_ERR_USER_INPUT,
      "ts_dt = %g exceeds the explicit stable limit %g of %s (omega_max = %g rad/s): reduce ts_dt, use an "
      "implicit ts_type (alpha2, bdf, beuler, theta), or pass -force_dt true",
      summary.dt, limit, summary.integrator.c_str(), omega);
  PetscFunctionReturn(PETSC_SUCCESS);
}

// TSSolve until ts_max_time. The step count that ends a fixed-step run at ts_max_time is a cap
// of ours, not the user's: after a rejected step (the step was shortened) keep going.
PetscErrorCode SolveToEnd(DynamicRun &run, TS ts, TSConvergedReason *reason) {
  PetscFunctionBeginUser;
  for (;;) {
    PetscCall(TSSolve(ts, nullptr));
    PetscCall(TSGetConvergedReason(ts, reason));
    PetscReal reached, step_size;
    PetscInt step_number;
    PetscCall(TSGetTime(ts, &reached));
    PetscCall(TSGetTimeStep(ts, &step_size));
    PetscCall(TSGetStepNumber(ts, &step_number));
    if (*reason != TS_CONVERGED_ITS || run.step_cap == 0 || !run.failure.empty() ||
        reached >= run.final_time - 1e-9 * step_size || step_size <= 0 || step_number >= run.step_limit)
      break;
    run.step_cap =
        std::min<PetscInt>(run.step_limit, step_number + (PetscInt)std::ceil((run.final_time - reached) /
                                                                             step_size * (1 - 1e-12)));
    PetscCall(TSSetMaxSteps(ts, run.step_cap));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

// Counts and status into the summary; the last state becomes the simulation's.
PetscErrorCode RecordResults(DynamicRun &run, TS ts, TSConvergedReason reason) {
  Simulation &s = *run.simulation;
  RunSummary &summary = s.MutableSummary();
  PetscFunctionBeginUser;
  PetscCall(TSGetStepNumber(ts, &summary.steps));
  PetscCall(TSGetSolveTime(ts, &summary.time));
  if (run.interrupted)
    summary.status = "interrupted: " + run.failure;
  else if (!run.failure.empty())
    summary.status = run.failure;
  else if (reason < 0) {
    char message[256];
    std::snprintf(message, sizeof(message), "time stepping failed at step %d, t = %.6g: %s",
                  (int)summary.steps, summary.time, TSConvergedReasons[reason]);
    summary.status = message;
    PetscCall(s.Print("mss: %s\n", message));
  }
  PetscCall(run.formulation->LoadState(ts));
  PetscCall(VecCopy(run.formulation->Positions(), s.Positions()));
  PetscCall(VecCopy(run.formulation->Velocity(), s.Velocities()));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// The solver counts of a segment, added to the run's.
PetscErrorCode AddSolverCounts(TS ts, RunSummary &summary) {
  PetscInt rejected, nonlinear, linear;
  PetscFunctionBeginUser;
  PetscCall(TSGetStepRejections(ts, &rejected));
  PetscCall(TSGetSNESIterations(ts, &nonlinear));
  PetscCall(TSGetKSPIterations(ts, &linear));
  summary.rejected_steps += rejected;
  summary.nonlinear_iterations += nonlinear;
  summary.linear_iterations += linear;
  PetscFunctionReturn(PETSC_SUCCESS);
}

// A topology change after the segment's last step: the state as a checkpoint holds it (the start
// forces left out where a change alters them) moves to the changed lattice.
PetscErrorCode ApplyChange(DynamicRun &run, TS ts) {
  Simulation &s = *run.simulation;
  PetscReal time, dt;
  PetscInt step;
  PetscFunctionBeginUser;
  PetscCall(TSGetTime(ts, &time));
  PetscCall(TSGetTimeStep(ts, &dt));
  PetscCall(TSGetStepNumber(ts, &step));
  PetscCall(run.formulation->LoadState(ts));
  IntegratorCheckpoint integrator;
  integrator.previous_time = time;
  PetscCall(run.formulation->SaveState(ts, integrator));
  std::vector<std::pair<std::string, Vec>> vectors = {{"position", run.formulation->Positions()},
                                                      {"velocity", run.formulation->Velocity()}};
  for (const auto &entry : integrator.vectors) // a set-up without a change keeps the start forces
    if (entry.first != "start_force" || run.change.Empty()) vectors.push_back(entry);
  const size_t own = vectors.size();
  CheckpointHeader header;
  PetscCall(s.CheckpointState(time, step, dt, integrator.previous_time, integrator.scalars, header, vectors));
  PetscCall(s.ChangeTopology(run.change, header, vectors));
  for (size_t n = own; n < vectors.size(); ++n)
    PetscCall(VecDestroy(&vectors[n].second));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// A restart: the changes due at the checkpoint's state (a checkpoint is written before the
// changes of its step are found), applied before the first step.
PetscErrorCode ChangesAtRestart(Simulation &s) {
  PetscFunctionBeginUser;
  if (!s.IsRestart() || !s.Topology().Active()) PetscFunctionReturn(PETSC_SUCCESS);
  const CheckpointHeader header = s.RestartHeader();
  PetscCall(VecGhostUpdateBegin(s.Positions(), INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecGhostUpdateEnd(s.Positions(), INSERT_VALUES, SCATTER_FORWARD));
  s.System().MoveTools(header.time);
  TopologyChange change;
  PetscCall(s.Topology().Detect(s.System(), s.Positions(), header.time, change));
  if (change.Empty()) PetscFunctionReturn(PETSC_SUCCESS);
  std::vector<std::pair<std::string, Vec>> vectors;
  for (const std::string &name : header.vectors)
    if (name != "start_force" && s.Restart().Vector(name))
      vectors.push_back({name, s.Restart().Vector(name)});
  PetscCall(s.ChangeTopology(change, header, vectors));
  PetscFunctionReturn(PETSC_SUCCESS);
}

// The monitors of every dynamic run, in the order they are called.
void AttachMonitors(DynamicRun &run, const Scene &scene) {
  double loading_end = 0; // when the last displacement ramp ends (tools moving: never)
  for (const FaceCondition &face : scene.faces)
    if (face.kind != FaceKind::free) loading_end = std::max(loading_end, face.ramp);
  for (const ToolDescription &tool : scene.tools)
    if (ToolMovesAfter(tool.motion, loading_end)) loading_end = std::numeric_limits<double>::infinity();
  const double start_time = run.simulation->IsRestart() ? run.simulation->RestartHeader().time : 0.0;
  if (!scene.tools.empty()) run.monitors.push_back(CreateContactMonitor());
  if (scene.realtime) run.monitors.push_back(CreateRealtimeMonitor(start_time));
  run.monitors.push_back(CreateBlowUpMonitor());
  run.monitors.push_back(CreateInvertedCellMonitor());
  run.monitors.push_back(CreateEnergyGrowthMonitor(loading_end));
  run.monitors.push_back(CreateStopSignalMonitor());
  run.monitors.push_back(CreateCheckpointMonitor(scene.checkpoint_interval, start_time));
  run.monitors.push_back(CreateFrameMonitor());
  run.monitors.push_back(CreateProgressMonitor(scene.progress_interval, run.final_time));
}

// One segment of a dynamic run: from the current state to ts_max_time, a failure or a topology
// change (then applied: `changed` is set and the next segment continues from the changed state).
PetscErrorCode RunSegment(Simulation &s, bool first, bool &changed) {
  PetscFunctionBeginUser;
  changed = false;
  PetscCall(InitialVelocity(s));
  char type[64] = "";
  PetscBool given;
  PetscCall(PetscOptionsGetString(nullptr, nullptr, "-ts_type", type, sizeof(type), &given));
  if (given)
    s.MutableSummary().integrator_choice = "given (ts_type)";
  else
    std::snprintf(type, sizeof(type), "%s",
                  DefaultIntegrator(s.Model().MaterialConstants(), s.Model().Materials(), s.GetScene(),
                                    s.MutableSummary().integrator_choice)
                      .c_str());
  std::unique_ptr<Formulation> formulation;
  PetscCall(CreateFormulation(type, s.System(), {s.Positions(), s.Velocities(), s.Forces()}, formulation));
  TS ts;
  PetscCall(CreateTS(s.Comm(), type, &ts));
  const LinearSolverSetup linear_solver = [&s](KSP ksp) {
    return SetDefaultLinearSolver(ksp, s, direct_solver_particle_limit_dynamic);
  };
  PetscCall(formulation->Setup(ts, s.Restart(), linear_solver));
  const double lattice_omega = MaximumAngularFrequency(
      s.Model().MaterialConstants(), !formulation->VolumeTermImplicit(), formulation->LargestPressure());
  const double contact_squared =
      formulation->ContactTermImplicit() ? 0.0 : s.System().ContactFrequencySquared();
  const double omega = std::sqrt(lattice_omega * lattice_omega + contact_squared);
  s.MutableSummary().stable_dt = 2.0 / omega;
  PetscCall(SetDefaults(s, *formulation, 2.0 / omega, ts));
  DynamicRun run;
  run.simulation = &s;
  run.formulation = formulation.get();
  run.restore_state = s.IsRestart() && formulation->HasState(s.Restart());
  PetscCall(TSSetApplicationContext(ts, &run));
  PetscCall(TSSetPostStep(ts, PostStep));
  PetscCall(TSSetPreStep(ts, PreStep));
  PetscCall(TSSetFromOptions(ts));
  PetscCall(CheckUnusedOptions(s.Comm(), true));
  KSP ksp;
  PetscCall(formulation->LinearSolver(ts, &ksp));
  if (ksp) PetscCall(ChooseNewtonMatrix(s, ksp));
  PetscCall(TSGetMaxTime(ts, &run.final_time));
  PetscCall(IntegratorName(ts, s.MutableSummary().integrator));
  PetscCall(FitFixedSteps(run, ts));
  PetscCall(TSGetTimeStep(ts, &s.MutableSummary().dt));
  if (formulation->IsExplicit())
    PetscCall(CheckStableStep(s, ts, omega));
  else
    PetscCall(s.Print("mss: implicit %s: dt = %.4g (explicit Verlet limit would be %.4g)\n",
                      s.Summary().integrator.c_str(), s.Summary().dt, 2.0 / omega));

  AttachMonitors(run, s.GetScene());
  if (first) PetscCall(s.System().Tools().OpenInputs(s.IsRestart()));
  TSConvergedReason reason;
  PetscCall(SolveToEnd(run, ts, &reason));
  PetscCall(AddSolverCounts(ts, s.MutableSummary()));
  changed = run.failure.empty() && (!run.change.Empty() || run.change.set_up_anew);
  if (changed)
    PetscCall(ApplyChange(run, ts));
  else {
    PetscCall(s.System().Tools().CloseInputs());
    PetscCall(RecordResults(run, ts, reason));
  }
  PetscCall(TSDestroy(&ts));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace

PetscErrorCode RunDynamic(Simulation &s) {
  PetscFunctionBeginUser;
  PetscCall(ChangesAtRestart(s));
  bool changed = true;
  for (bool first = true; changed; first = false)
    PetscCall(RunSegment(s, first, changed));
  PetscFunctionReturn(PETSC_SUCCESS);
}

} // namespace mss
