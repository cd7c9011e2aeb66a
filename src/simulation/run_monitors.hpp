// Monitors of a dynamic run, attached to it one by one and called after every step in order: the
// checks that stop a failing run (blow-up, inverted cell, energy growth), stop signals,
// checkpoints, frames and progress lines. A monitor that sets StepView::message stops the run
// (the later monitors are not called for that step).
#pragma once

#include "simulation/formulation.hpp"
#include "simulation/simulation.hpp"

#include <memory>
#include <string>

namespace mss {

/// One completed step as the monitors see it; the state and its volume statistics are loaded on
/// first use and shared by the monitors of the step.
class StepView {
public:
  StepView(TS ts, Simulation &simulation, Formulation &formulation, bool check);
  TS Ts() const { return ts_; }
  PetscInt Step() const { return step_; }
  double Time() const { return time_; }
  /// Whether this is a step on which the run's state is checked (every few steps, and the last).
  bool Check() const { return check_; }
  Simulation &GetSimulation() const { return simulation_; }
  Formulation &GetFormulation() const { return formulation_; }
  /// The formulation's Positions() and Velocity() hold the step's state after this.
  PetscErrorCode LoadState();
  /// The volume statistics of the step's state, computed once (volumes only: no spring strain).
  PetscErrorCode Volume(const VolumeStatistics **volume);

  std::string message;         ///< set by a monitor to stop the run
  bool stop_requested = false; ///< a stop signal reached some rank
  bool interrupted = false;    ///< the run stops for a signal, with a checkpoint

private:
  TS ts_;
  Simulation &simulation_;
  Formulation &formulation_;
  PetscInt step_ = 0;
  double time_ = 0;
  bool check_ = false, state_loaded_ = false, volume_computed_ = false;
  VolumeStatistics volume_;
};

class RunMonitor {
public:
  virtual ~RunMonitor() = default;
  virtual PetscErrorCode AfterStep(StepView &step) = 0;
};

/// The tools' contact after the step: friction histories, reports, live input (first, so that
/// the later monitors see the step's tool state).
std::unique_ptr<RunMonitor> CreateContactMonitor();
/// Paces simulated time to the wall clock (realtime true) and records the lag into the summary.
std::unique_ptr<RunMonitor> CreateRealtimeMonitor(double start_time);
/// Non-finite positions or velocities (checked on check steps: a non-finite state stays so).
std::unique_ptr<RunMonitor> CreateBlowUpMonitor();
/// A cell with V/V0 <= 0.
std::unique_ptr<RunMonitor> CreateInvertedCellMonitor();
/// Total energy growing by half after the loading ended (a passive system does not gain energy).
std::unique_ptr<RunMonitor> CreateEnergyGrowthMonitor(double loading_end);
/// SIGTERM or SIGUSR1 on any rank.
std::unique_ptr<RunMonitor> CreateStopSignalMonitor();
/// A checkpoint every `interval` of simulated time after start_time (0: none), and one when a stop
/// was requested (which then interrupts the run).
std::unique_ptr<RunMonitor> CreateCheckpointMonitor(double interval, double start_time);
/// A frame and a history row every output_interval.
std::unique_ptr<RunMonitor> CreateFrameMonitor();
/// A progress line every `interval` wall seconds (0: none).
std::unique_ptr<RunMonitor> CreateProgressMonitor(double interval, double final_time);

} // namespace mss
