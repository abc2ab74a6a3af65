#pragma once
// The command-line option --mpc-solver newton|fast-gradient of needle_controller and the
// needle_insertion runner, mapped to the controller's mpc::MpcSolver (firmware/mpc/README.md).
#include <CLI/CLI.hpp>
#include <map>
#include <string>

#include "firmware/mpc/tracking_mpc.hpp"

namespace needle::app {

inline const std::map<std::string, mpc::MpcSolver>& mpc_solver_names() {
  static const std::map<std::string, mpc::MpcSolver> names{
      {"newton", mpc::MpcSolver::kNewton}, {"fast-gradient", mpc::MpcSolver::kFastGradient}};
  return names;
}

inline const char* mpc_solver_name(mpc::MpcSolver solver) {
  return solver == mpc::MpcSolver::kFastGradient ? "fast-gradient" : "newton";
}

inline CLI::Option* add_mpc_solver_option(CLI::App& app, mpc::MpcSolver& solver) {
  // Parsed as a name (an enum of uint8_t would be printed and read as a character).
  return app
      .add_option_function<std::string>(
          "--mpc-solver",
          [&solver](const std::string& name) { solver = mpc_solver_names().at(name); },
          "MPC QP solver: newton (augmented Lagrangian, projected Newton, active-set polish; "
          "default) or "
          "fast-gradient (a-priori certified iteration count on the input box; a solution that "
          "leaves a "
          "joint position/velocity row makes the supervisor hold; ~48 M instructions per cycle, "
          "not "
          "real-time at 5 ms on the development host)")
      ->check(CLI::IsMember({"newton", "fast-gradient"}))
      ->default_str("newton");
}

}  // namespace needle::app
