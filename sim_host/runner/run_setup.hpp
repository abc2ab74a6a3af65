#pragma once
// Everything a needle-insertion run is made of, prepared offline on the host: the scenario, the
// planned path (codegen/path), the GP hyperparameters (fitted on a separate pre-operative
// recording of the same patient's breathing, or read from a parameter file) and the
// controller's configuration pointing at them. Throws std::runtime_error with a clear message.
#include <cstdint>
#include <optional>
#include <string>

#include "codegen/gp/gp_parameter_file.hpp"
#include "codegen/path/path_planner.hpp"
#include "firmware/control/controller_config.hpp"
#include "sim_host/sim/scenario.hpp"

namespace needle::runner {

struct SetupOptions {
  std::string scenario_file;      // required
  std::string motion_trace_file;  // replaces the scenario's motion by this trace (project format)
  std::string intervention_file;  // default: codegen/path/default_intervention.json
  std::optional<double> insertion_speed_m_s = 0.01;  // 10 cm in 10 s; empty: the file's
  std::optional<double>
      approach_duration_s;  // overrides of the intervention file (short test runs)
  std::optional<double> dwell_at_entry_s;
  std::string gp_parameters_file;  // empty: fit on a pre-operative recording
  std::optional<std::uint64_t> seed;
  bool reactive = false;
  bool gp_only = false;  // the GPs without the autoregressions they are stacked with
  int actuation_delay_cycles = 1;
  double disturbance_observer_gain = 0.2;
  double reference_smoothing_s = 0.03;  // fade of GP posterior jumps into the reference, 0 = off
  mpc::MpcSolver mpc_solver = mpc::MpcSolver::kNewton;
  double preop_recording_s = 70.0;  // length of the synthetic pre-operative recording
};

struct RunSetup {
  sim::Scenario scenario;
  path::PlannedPath path;
  std::size_t insertion_start_index = 0;
  std::size_t insertion_end_index = 0;
  codegen::GpParameterSet gp;
  std::string gp_source;                 // "fitted on ..." / file name
  control::ControllerConfig controller;  // controller.path points into path.samples
};

std::string default_intervention_file();
// The setup's controller config points into the returned object: keep it alive, do not copy
// it around without calling refresh_pointers().
void make_setup(const SetupOptions& options, RunSetup& setup);
void refresh_pointers(RunSetup& setup);

}  // namespace needle::runner
