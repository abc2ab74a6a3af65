#pragma once
// What the product controller runs on, from the operator's files: the planned path
// (plan_path's path file, CRC-checked and re-validated on load), the GP parameter file (gp_fit's,
// checksummed) and the registration of the target (its nominal pose in the robot base frame,
// the tracker is registered to it). Every problem is a std::runtime_error naming the file and
// the reason; nothing half-loaded is ever used.
#include <Eigen/Core>
#include <string>

#include "codegen/gp/gp_parameter_file.hpp"
#include "codegen/path/path_planner.hpp"
#include "firmware/control/controller_config.hpp"

namespace needle::app {

struct ProductFiles {
  std::string gp_parameters_file;
  std::string path_file;
  Eigen::Vector3d target_abc_deg =
      Eigen::Vector3d::Zero();  // KUKA A, B, C of the target at planning
  double tracker_latency_s = 0.015;
  bool reactive = false;  // baseline: last measurement held instead of the GP prediction
  // Tuning (the in-process runner's defaults, sim_host/runner/run_setup.hpp).
  int actuation_delay_cycles = 1;
  double disturbance_observer_gain = 0.2;
  double reference_smoothing_s = 0.03;
  mpc::MpcSolver mpc_solver = mpc::MpcSolver::kNewton;
};

struct ProductSetup {
  path::PlannedPath path;
  codegen::GpParameterSet gp;
  control::ControllerConfig controller;  // points into path.samples: keep the object in place
};

// Fills `setup` (configured but not yet given to the controller). Throws std::runtime_error.
void load_product_setup(const ProductFiles& files, ProductSetup& setup);

}  // namespace needle::app
