#pragma once
// The runner set-up the closed-loop and fault tests share: the default scenario, the GP
// hyperparameters fitted once on its pre-operative recording (tests/data; the fit itself is
// tested in tests/gp and runs in the vcan0 acceptance run) and a 10 cm insertion at 20 mm/s.
// Header only: the including target defines NEEDLE_SOURCE_DIR and links the runner.
#include <string>

#include "sim_host/runner/run_setup.hpp"

namespace needle::test {

inline runner::SetupOptions default_insertion(double approach_duration_s, double dwell_at_entry_s) {
  runner::SetupOptions o;
  o.scenario_file = std::string(NEEDLE_SOURCE_DIR) + "/sim_host/sim/scenarios/default.json";
  o.gp_parameters_file =
      std::string(NEEDLE_TEST_DATA_DIR) + "/closed_loop_gp_parameters_phase_clock.json";
  o.approach_duration_s = approach_duration_s;
  o.dwell_at_entry_s = dwell_at_entry_s;
  o.insertion_speed_m_s = 0.02;
  return o;
}

}  // namespace needle::test
