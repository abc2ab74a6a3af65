#include "hal/app/product_setup.hpp"

#include <stdexcept>

#include "codegen/path/path_file.hpp"
#include "firmware/gp/pose_coordinates.hpp"

namespace needle::app {

void load_product_setup(const ProductFiles& files, ProductSetup& setup) {
  path::PlannerMargins margins;
  std::string error;
  if (!path::read_path_file(files.path_file, setup.path, margins, error))
    throw std::runtime_error("path file " + files.path_file + " refused: " + error);
  std::size_t insertion_start = 0, insertion_end = 0;
  for (std::size_t i = 0; i < setup.path.phases.size(); ++i) {
    if (setup.path.phases[i] == path::Phase::kInsertion && insertion_start == 0)
      insertion_start = i;
    if (setup.path.phases[i] == path::Phase::kDwellAtGoal && insertion_end == 0) insertion_end = i;
  }
  if (insertion_start == 0 || insertion_end <= insertion_start)
    throw std::runtime_error("path file " + files.path_file +
                             " refused: it has no insertion phase");
  try {
    setup.gp = codegen::read_gp_parameters(files.gp_parameters_file);
  } catch (const std::exception& e) {
    throw std::runtime_error("GP parameter file " + files.gp_parameters_file +
                             " refused: " + e.what());
  }
  if (!(files.tracker_latency_s >= 0.0 && files.tracker_latency_s < 0.5))
    throw std::runtime_error("tracker latency must be in [0, 0.5) s");

  control::ControllerConfig& c = setup.controller;
  c = control::ControllerConfig{};
  c.path = setup.path.samples.data();
  c.path_samples = setup.path.samples.size();
  c.insertion_start_index = insertion_start;
  c.insertion_end_index = insertion_end;
  c.clik.goal_position_m = setup.path.goal_position_m;
  c.clik.flange_to_tool = setup.path.flange_to_tip;
  gp::TrackedPose goal;
  goal.position_mm = setup.path.goal_position_m * 1e3;
  goal.abc_deg = gp::abc_deg_from_rotation(
      gp::rotation_from_abc_deg(files.target_abc_deg));  // canonical A, B, C
  c.predictor = codegen::predictor_config(setup.gp, goal);
  // As the in-process runner (sim_host/runner/run_setup.cpp): a 300 ms occlusion is bridged by
  // the prediction, stale only after 500 ms without a valid sample.
  c.supervisor.tracking_stale_cycles = 100;
  c.tracker_latency_s = files.tracker_latency_s;
  c.reactive = files.reactive;
  c.actuation_delay_cycles = files.actuation_delay_cycles;
  c.disturbance_observer_gain = files.disturbance_observer_gain;
  c.reference_smoothing_s = files.reference_smoothing_s;
  c.mpc_solver = files.mpc_solver;
}

}  // namespace needle::app
