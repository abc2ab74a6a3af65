#include "sim_host/runner/run_setup.hpp"

#include <cmath>
#include <stdexcept>

#include "codegen/gp/trace_fit.hpp"
#include "codegen/path/path_file.hpp"
#include "firmware/gp/pose_coordinates.hpp"
#include "firmware/robot/rotation.hpp"
#include "sim_host/motion/breathing_motion.hpp"

namespace needle::runner {

std::string default_intervention_file() {
  return std::string(NEEDLE_SOURCE_DIR) + "/codegen/path/default_intervention.json";
}

namespace {

codegen::Trace preop_recording(const sim::Scenario& scenario, double duration_s) {
  if (scenario.motion == sim::MotionSource::kTrace) {
    // A recorded trace: its beginning stands for the pre-operative recording.
    return sim::scenario_motion(scenario);
  }
  sim::BreathingConfig c = scenario.breathing;
  c.duration_s = duration_s;
  c.sample_rate_hz = scenario.tracker.rate_hz;
  c.noise_sd_mm = scenario.tracker.noise_sd_m * 1e3;
  c.angle_noise_sd_deg = scenario.tracker.angle_noise_sd_rad * 180.0 / robot::kPi;
  c.dropout_probability = scenario.tracker.dropout_probability;
  c.with_angles = true;
  c.base_abc_deg = {0.0, 0.0, 0.0};
  c.seed = scenario.seed * 7919 + 17;  // another session of the same patient, not the run's noise
  return sim::generate_breathing(c).measured;
}

}  // namespace

void refresh_pointers(RunSetup& setup) {
  setup.controller.path = setup.path.samples.data();
  setup.controller.path_samples = setup.path.samples.size();
}

namespace {

// The scenario file with the command line's motion trace and seed in place of its own.
sim::Scenario load_scenario_with_overrides(const SetupOptions& options) {
  sim::Scenario scenario = sim::load_scenario(options.scenario_file);
  if (!options.motion_trace_file.empty()) {
    scenario.motion = sim::MotionSource::kTrace;
    scenario.trace_file = options.motion_trace_file;
  }
  if (options.seed) {
    scenario.seed = *options.seed;
    scenario.breathing.seed = *options.seed;
    scenario.tracker.seed = *options.seed * 2 + 1;
  }
  return scenario;
}

// The intervention file with the command line's overrides; its goal and home pose must be the
// scenario's.
path::InterventionFile read_intervention(const SetupOptions& options, const sim::Scenario& scenario,
                                         const std::string& intervention_file) {
  path::InterventionFile intervention;
  std::string error;
  if (!path::read_intervention_file(intervention_file, intervention, error))
    throw std::runtime_error(intervention_file + ": " + error);
  if (options.insertion_speed_m_s)
    intervention.intervention.insertion_speed_m_s = *options.insertion_speed_m_s;
  if (options.approach_duration_s)
    intervention.intervention.approach_duration_s = *options.approach_duration_s;
  if (options.dwell_at_entry_s)
    intervention.intervention.dwell_at_entry_s = *options.dwell_at_entry_s;
  const double goal_mismatch_m =
      (intervention.intervention.goal_tip_position_m - scenario.goal.position_m).norm();
  if (goal_mismatch_m > 1e-6)
    throw std::runtime_error("the intervention's goal (" + intervention_file +
                             ") and the scenario's goal (" + scenario.source + ") differ by " +
                             std::to_string(goal_mismatch_m) + " m");
  for (int j = 0; j < kJoints; ++j) {
    const double home = intervention.intervention.home_q_rad(j);
    const double start = scenario.initial_q_deg[static_cast<std::size_t>(j)] * robot::kPi / 180.0;
    if (std::fabs(home - start) > 1e-6)
      throw std::runtime_error("the path's home pose and the scenario's initial_q_deg differ on A" +
                               std::to_string(j + 1));
  }
  return intervention;
}

// Plans the path and finds its insertion phase (setup.path, insertion_start/end_index).
void plan_insertion_path(const SetupOptions& options, RunSetup& setup) {
  const std::string intervention_file =
      options.intervention_file.empty() ? default_intervention_file() : options.intervention_file;
  const path::InterventionFile intervention =
      read_intervention(options, setup.scenario, intervention_file);
  path::PlanResult plan = path::plan_path(intervention.intervention, intervention.margins);
  if (!plan.ok())
    throw std::runtime_error(intervention_file + ": path planning failed: " + plan.reason);
  setup.path = std::move(plan.path);
  setup.insertion_start_index = setup.insertion_end_index = 0;
  for (std::size_t i = 0; i < setup.path.phases.size(); ++i) {
    if (setup.path.phases[i] == path::Phase::kInsertion && setup.insertion_start_index == 0)
      setup.insertion_start_index = i;
    if (setup.path.phases[i] == path::Phase::kDwellAtGoal && setup.insertion_end_index == 0)
      setup.insertion_end_index = i;
  }
  if (setup.insertion_start_index == 0 || setup.insertion_end_index <= setup.insertion_start_index)
    throw std::runtime_error("planned path has no insertion phase");
}

// GP hyperparameters: read from the parameter file, or fitted on a pre-operative recording.
void choose_gp_parameters(const SetupOptions& options, RunSetup& setup) {
  if (!options.gp_parameters_file.empty()) {
    setup.gp = codegen::read_gp_parameters(options.gp_parameters_file);
    setup.gp_source = options.gp_parameters_file;
    return;
  }
  const codegen::Trace recording = preop_recording(setup.scenario, options.preop_recording_s);
  codegen::TraceFitOptions fit;
  fit.fit_s = std::min(60.0, recording.t_s.back() - recording.t_s.front());
  setup.gp = codegen::fit_trace(recording, fit).parameters;
  setup.gp_source =
      "fitted on a " + std::to_string(static_cast<int>(fit.fit_s)) + " s pre-operative recording";
}

void configure_controller(const SetupOptions& options, RunSetup& setup) {
  const sim::Scenario& scenario = setup.scenario;
  control::ControllerConfig& c = setup.controller;
  c = control::ControllerConfig{};
  c.insertion_start_index = setup.insertion_start_index;
  c.insertion_end_index = setup.insertion_end_index;
  c.clik.goal_position_m = setup.path.goal_position_m;
  c.clik.flange_to_tool = setup.path.flange_to_tip;
  gp::TrackedPose goal;
  goal.position_mm = scenario.goal.position_m * 1e3;
  goal.abc_deg = gp::abc_deg_from_rotation(scenario.goal.rotation);
  c.predictor = codegen::predictor_config(setup.gp, goal);
  c.predictor.autoregression.enabled = !options.gp_only;
  // The 300 ms occlusion of the default scenario is bridged by the prediction: stale only
  // after 500 ms without a valid sample (the supervisor's default, 150 ms, would hold).
  c.supervisor.tracking_stale_cycles = 100;
  c.tracker_latency_s = scenario.tracker.latency_s;
  c.reactive = options.reactive;
  c.actuation_delay_cycles = options.actuation_delay_cycles;
  c.disturbance_observer_gain = options.disturbance_observer_gain;
  c.reference_smoothing_s = options.reference_smoothing_s;
  c.mpc_solver = options.mpc_solver;
}

}  // namespace

void make_setup(const SetupOptions& options, RunSetup& setup) {
  setup.scenario = load_scenario_with_overrides(options);
  plan_insertion_path(options, setup);
  choose_gp_parameters(options, setup);
  configure_controller(options, setup);
  refresh_pointers(setup);
}

}  // namespace needle::runner
