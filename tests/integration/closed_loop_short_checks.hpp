#pragma once
// The short insertion shared by the closed-loop tests (test_closed_loop_short.cpp with the
// default MPC solver, test_closed_loop_fast_gradient.cpp with the fast-gradient one): its set-up,
// the run with every step() under an allocation guard, and its acceptance figures.
#include <cstddef>
#include <functional>
#include <string>

#include "sim_host/runner/closed_loop.hpp"

namespace needle::runner::test {

// Default scenario, the GP of tests/data, 2 s approach, 10 cm at 20 mm/s (~5 s): in 16 s the
// window fills (~6.3 s), the needle approaches (~2.2 s), inserts (~5.5 s) and holds.
SetupOptions short_insertion_options();

// Runs the insertion in lockstep over the in-process CAN bus; on_cycle (may be empty) sees every
// cycle's telemetry. Counts the heap allocations made inside step() into allocations.
nlohmann::json run_short_insertion(
    RunSetup& setup, const std::string& out_name, std::size_t& allocations,
    std::function<void(const control::Telemetry&, const CycleContext&)> on_cycle = {});

// The acceptance figures: inserted, holding at the goal, no limit violated, no frame lost, tip
// within 0.1 mm / 0.01 deg of the reference and 0.25 mm rms / 1 mm / 0.1 deg of the truth.
void expect_short_insertion_accepted(const nlohmann::json& summary);

// Tip figures within 10 % + 5 um (5e-4 deg) of the default solver's on the host
// (tests/data/closed_loop_short_host.json). print: also print each pair of figures.
void expect_close_to_host_figures(const nlohmann::json& summary, const std::string& what,
                                  bool print);

}  // namespace needle::runner::test
