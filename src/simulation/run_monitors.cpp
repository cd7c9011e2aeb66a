// The monitors of a dynamic run.
#include "simulation/run_monitors.hpp"

#include "common/signals.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

namespace mss {

StepView::StepView(TS ts, Simulation &simulation, Formulation &formulation, bool check)
    : ts_(ts), simulation_(simulation), formulation_(formulation), check_(check) {
  TSGetStepNumber(ts, &step_);
  PetscReal time;
  TSGetTime(ts, &time);
  time_ = time;
}

PetscErrorCode StepView::LoadState() {
  PetscFunctionBeginUser;
  if (!state_loaded_) PetscCall(formulation_.LoadState(ts_));
  state_loaded_ = true;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode StepView::Volume(const VolumeStatistics **volume) {
  PetscFunctionBeginUser;
  if (!volume_computed_) {
    PetscCall(LoadState());
    PetscCall(simulation_.Model().ComputeVolumeStatistics(formulation_.Positions(), volume_, false));
    volume_computed_ = true;
  }
  *volume = &volume_;
  PetscFunctionReturn(PETSC_SUCCESS);
}

namespace {

// "(i, j, k)" of a cell id (the first cell for -1).
std::string CellText(const Simulation &s, GlobalId cell) {
  const auto index = s.Lattice().GetLattice().CellIndex(std::max<GlobalId>(cell, 0));
  return "(" + std::to_string(index[0]) + ", " + std::to_string(index[1]) + ", " + std::to_string(index[2]) +
         ")";
}

// What to change when a run goes unstable.
std::string Remedy(const StepView &step) {
  char text[160];
  if (step.GetFormulation().IsExplicit())
    std::snprintf(text, sizeof(text), "reduce ts_dt (stable estimate %.4g) or use an implicit ts_type",
                  step.GetSimulation().Summary().stable_dt);
  else
    std::snprintf(text, sizeof(text),
                  "reduce ts_dt, use adaptive steps (-ts_adapt_type basic) or add damping");
  return text;
}

std::string Format(const char *format, ...) __attribute__((format(printf, 1, 2)));
std::string Format(const char *format, ...) {
  char text[512];
  va_list arguments;
  va_start(arguments, format);
  std::vsnprintf(text, sizeof(text), format, arguments);
  va_end(arguments);
  return text;
}

class BlowUpMonitor : public RunMonitor {
  PetscErrorCode AfterStep(StepView &step) override {
    PetscFunctionBeginUser;
    if (!step.Check()) PetscFunctionReturn(PETSC_SUCCESS);
    Vec state;
    PetscReal norm;
    PetscCall(TSGetSolution(step.Ts(), &state));
    PetscCall(VecNorm(state, NORM_INFINITY, &norm));
    if (!PetscIsInfOrNanReal(norm)) PetscFunctionReturn(PETSC_SUCCESS);
    const VolumeStatistics *volume =
        nullptr; // volume statistics treat NaN as the minimum: the first bad cell
    PetscCall(step.Volume(&volume));
    const Simulation &s = step.GetSimulation();
    step.message = Format("blow-up: non-finite positions or velocities at step %d, t = %.6g, cell %s; %s",
                          (int)step.Step(), step.Time(), CellText(s, volume->minimum_cell).c_str(),
                          Remedy(step).c_str());
    PetscFunctionReturn(PETSC_SUCCESS);
  }
};

class InvertedCellMonitor : public RunMonitor {
  PetscErrorCode AfterStep(StepView &step) override {
    PetscFunctionBeginUser;
    if (!step.Check()) PetscFunctionReturn(PETSC_SUCCESS);
    const VolumeStatistics *volume = nullptr;
    PetscCall(step.Volume(&volume));
    if (volume->minimum_ratio > 0) PetscFunctionReturn(PETSC_SUCCESS);
    step.message =
        Format("inverted cell: V/V0 = %.4g at cell %s (id %lld), step %d, t = %.6g; %s",
               volume->minimum_ratio, CellText(step.GetSimulation(), volume->minimum_cell).c_str(),
               (long long)volume->minimum_cell, (int)step.Step(), step.Time(), Remedy(step).c_str());
    PetscFunctionReturn(PETSC_SUCCESS);
  }
};

class EnergyGrowthMonitor : public RunMonitor {
public:
  explicit EnergyGrowthMonitor(double loading_end) : loading_end_(loading_end) {}
  PetscErrorCode AfterStep(StepView &step) override {
    PetscFunctionBeginUser;
    if (!step.Check() || step.Time() < loading_end_) PetscFunctionReturn(PETSC_SUCCESS);
    Simulation &s = step.GetSimulation();
    const VolumeStatistics *volume = nullptr;
    PetscCall(step.Volume(&volume));
    ModelEnergy energy;
    double kinetic;
    PetscCall(s.Model().ComputeEnergy(step.GetFormulation().Positions(), energy));
    PetscCall(s.System().KineticEnergy(step.GetFormulation().Velocity(), &kinetic));
    const double total = energy.Potential() + kinetic;
    const double floor = 1e-9 * s.GetScene().material.young_modulus * s.Summary().volume_initial;
    if (!has_reference_) {
      reference_ = total, has_reference_ = true;
    } else if (total > reference_ + 0.5 * std::abs(reference_) + floor) {
      step.message =
          Format("energy growth: total energy %.6g J exceeds %.6g J (end of loading) at step %d, t = "
                 "%.6g (most compressed cell %s, V/V0 = %.4g); %s",
                 total, reference_, (int)step.Step(), step.Time(), CellText(s, volume->minimum_cell).c_str(),
                 volume->minimum_ratio, Remedy(step).c_str());
    }
    PetscFunctionReturn(PETSC_SUCCESS);
  }

private:
  double loading_end_;
  double reference_ = 0; ///< total energy at the first check after all ramps ended
  bool has_reference_ = false;
};

class StopSignalMonitor : public RunMonitor {
  PetscErrorCode AfterStep(StepView &step) override {
    PetscFunctionBeginUser;
    PetscCall(StopRequested(step.GetSimulation().Comm(), &step.stop_requested));
    PetscFunctionReturn(PETSC_SUCCESS);
  }
};

class CheckpointMonitor : public RunMonitor {
public:
  CheckpointMonitor(double interval, double start_time) : interval_(interval) {
    if (interval > 0) next_ = NextMultiple(start_time, interval);
  }
  PetscErrorCode AfterStep(StepView &step) override {
    PetscFunctionBeginUser;
    const bool due = interval_ > 0 && step.Time() >= next_ - 1e-9 * interval_;
    if (!due && !step.stop_requested) PetscFunctionReturn(PETSC_SUCCESS);
    std::string path;
    PetscCall(Write(step, path));
    if (interval_ > 0) next_ = NextMultiple(step.Time(), interval_);
    if (step.stop_requested) {
      step.message = Format("stopped by signal at step %d, t = %.6g; checkpoint %s", (int)step.Step(),
                            step.Time(), path.c_str());
      step.interrupted = true;
    }
    PetscFunctionReturn(PETSC_SUCCESS);
  }

private:
  // The TS state: positions, velocities and the integrator's own state where it carries one.
  static PetscErrorCode Write(StepView &step, std::string &path) {
    PetscReal dt;
    PetscFunctionBeginUser;
    PetscCall(TSGetTimeStep(step.Ts(), &dt));
    PetscCall(step.LoadState());
    Formulation &formulation = step.GetFormulation();
    IntegratorCheckpoint integrator;
    integrator.previous_time = step.Time();
    PetscCall(formulation.SaveState(step.Ts(), integrator));
    std::vector<std::pair<std::string, Vec>> vectors = {{"position", formulation.Positions()},
                                                        {"velocity", formulation.Velocity()}};
    vectors.insert(vectors.end(), integrator.vectors.begin(), integrator.vectors.end());
    PetscCall(step.GetSimulation().WriteCheckpoint(step.Time(), step.Step(), dt, integrator.previous_time,
                                                   vectors, integrator.scalars, path));
    PetscFunctionReturn(PETSC_SUCCESS);
  }

  double interval_, next_ = 0;
};

class FrameMonitor : public RunMonitor {
  PetscErrorCode AfterStep(StepView &step) override {
    PetscFunctionBeginUser;
    Simulation &s = step.GetSimulation();
    if (!s.FrameDue(step.Time())) PetscFunctionReturn(PETSC_SUCCESS);
    PetscCall(step.LoadState());
    PetscCall(s.WriteFrame(step.Time(), step.GetFormulation().Positions(), step.GetFormulation().Velocity()));
    PetscFunctionReturn(PETSC_SUCCESS);
  }
};

class ProgressMonitor : public RunMonitor {
public:
  ProgressMonitor(double interval, double final_time)
      : interval_(interval), final_time_(final_time), start_(MPI_Wtime()), next_(start_ + interval) {}
  PetscErrorCode AfterStep(StepView &step) override {
    PetscFunctionBeginUser;
    const double now = MPI_Wtime();
    if (interval_ <= 0 || now < next_) PetscFunctionReturn(PETSC_SUCCESS);
    const double elapsed = now - start_, fraction = step.Time() / final_time_;
    PetscCall(step.GetSimulation().Print("mss: t = %.6g of %.6g s, step %d, %.1f steps/s, %.0f s left\n",
                                         step.Time(), final_time_, (int)step.Step(), step.Step() / elapsed,
                                         fraction > 0 ? elapsed * (1 - fraction) / fraction : 0.0));
    next_ = now + interval_;
    PetscFunctionReturn(PETSC_SUCCESS);
  }

private:
  double interval_, final_time_, start_, next_;
};

class ContactMonitor : public RunMonitor {
  PetscErrorCode AfterStep(StepView &step) override {
    PetscFunctionBeginUser;
    PetscCall(step.LoadState());
    MechanicalSystem &system = step.GetSimulation().System();
    system.MoveTools(step.Time());
    PetscCall(system.Tools().Commit(step.GetFormulation().Positions(), step.Time()));
    PetscFunctionReturn(PETSC_SUCCESS);
  }
};

// Sleeps while simulated time is ahead of the wall clock; the lag is how far the wall clock is
// ahead of simulated time after a step (0 when on time).
class RealtimeMonitor : public RunMonitor {
public:
  explicit RealtimeMonitor(double start_time) : start_time_(start_time) {}
  PetscErrorCode AfterStep(StepView &step) override {
    PetscFunctionBeginUser;
    if (start_wall_ < 0) start_wall_ = MPI_Wtime() - (step.Time() - start_time_); // on time after step 1
    const double ahead = (step.Time() - start_time_) - (MPI_Wtime() - start_wall_);
    double lag = std::max(0.0, -ahead);
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &lag, 1, MPI_DOUBLE, MPI_MAX, step.GetSimulation().Comm()));
    RealtimeSummary &record = step.GetSimulation().MutableSummary().realtime;
    record.enabled = true;
    record.lag_maximum = std::max(record.lag_maximum, lag);
    record.lag_final = lag;
    record.steps_late += lag > 0;
    record.steps += 1;
    if (lag == 0 && ahead > 0) {
      const double until = start_wall_ + (step.Time() - start_time_);
      while (MPI_Wtime() < until)
        std::this_thread::sleep_for(
            std::chrono::microseconds(std::max(1, (int)((until - MPI_Wtime()) * 1e6))));
    }
    PetscFunctionReturn(PETSC_SUCCESS);
  }

private:
  double start_time_, start_wall_ = -1;
};

} // namespace

std::unique_ptr<RunMonitor> CreateContactMonitor() {
  return std::make_unique<ContactMonitor>();
}
std::unique_ptr<RunMonitor> CreateRealtimeMonitor(double start_time) {
  return std::make_unique<RealtimeMonitor>(start_time);
}
std::unique_ptr<RunMonitor> CreateBlowUpMonitor() {
  return std::make_unique<BlowUpMonitor>();
}
std::unique_ptr<RunMonitor> CreateInvertedCellMonitor() {
  return std::make_unique<InvertedCellMonitor>();
}
std::unique_ptr<RunMonitor> CreateEnergyGrowthMonitor(double loading_end) {
  return std::make_unique<EnergyGrowthMonitor>(loading_end);
}
std::unique_ptr<RunMonitor> CreateStopSignalMonitor() {
  return std::make_unique<StopSignalMonitor>();
}
std::unique_ptr<RunMonitor> CreateCheckpointMonitor(double interval, double start_time) {
  return std::make_unique<CheckpointMonitor>(interval, start_time);
}
std::unique_ptr<RunMonitor> CreateFrameMonitor() {
  return std::make_unique<FrameMonitor>();
}
std::unique_ptr<RunMonitor> CreateProgressMonitor(double interval, double final_time) {
  return std::make_unique<ProgressMonitor>(interval, final_time);
}

} // namespace mss
