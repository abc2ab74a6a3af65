// Timing-budget driver: the direct closed loop (default scenario, short insertion), every
// controller step() one callgrind region (tests/timing/instruction_budget.hpp). Covers start-up
// (GP window filling), approach and insertion, so the worst step includes a GP update with a
// full window, the horizon prediction, CLIK, the MPC and the linearisation.
// usage: closed_loop_budget_driver [duration_s [gp_parameter_file]]
// (a parameter file skips the hyperparameter fit, which is slow under callgrind)
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>

#include "sim_host/runner/closed_loop.hpp"
#include "tests/timing/instruction_budget.hpp"

int main(int argc, char** argv) {
  using namespace needle::runner;
  try {
    SetupOptions o;
    o.scenario_file = std::string(NEEDLE_SOURCE_DIR) + "/sim_host/sim/scenarios/default.json";
    o.approach_duration_s = 4.0;
    o.dwell_at_entry_s = 0.5;
    o.insertion_speed_m_s = 0.02;
    if (argc > 2) o.gp_parameters_file = argv[2];
    RunSetup setup;
    make_setup(o, setup);
    LoopOptions loop;
    loop.bus = Bus::kDirect;
    loop.duration_s = argc > 1 ? std::atof(argv[1]) : 13.0;
    loop.out_dir = (std::filesystem::temp_directory_path() / "needle_budget_driver").string();
    loop.progress = false;
    loop.before_step = [] { needle::timing::begin_region(); };
    loop.after_step = [] { needle::timing::end_region(); };
    const nlohmann::json s = run_closed_loop(setup, loop);
    std::printf("cycles %llu, final %s\n",
                static_cast<unsigned long long>(s["cycles"].get<std::uint64_t>()),
                s["supervisor_final_state"].get<std::string>().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "closed_loop_budget_driver: %s\n", e.what());
    return 1;
  }
  return 0;
}
