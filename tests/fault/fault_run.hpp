#pragma once
// One fault scenario run closed loop (controller vs the simulated LBR on the in-process CAN bus,
// lockstep) and what it showed: the supervisor's reaction to the fault (first transition after
// its onset, in cycles and ms), whether and when it resumed, whether the path advanced while
// holding, the joint limits as measured by this harness (not the controller's own flags), and
// the run's summary (tip error vs the simulator's truth). The run is short: the window fills in
// ~6.7 s, the approach ends at ~8.9 s and the insertion at ~14.9 s; faults start at 10 s.
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "firmware/control/controller.hpp"
#include "sim_host/runner/closed_loop.hpp"
#include "sim_host/runner/run_setup.hpp"
#include "sim_host/sim/scenario.hpp"
#include "sim_host/sim/tracker_faults.hpp"

namespace needle::fault {

inline constexpr double kFaultOnset_s = 10.0;  // during the insertion (8.9 s .. 14.9 s)

struct FaultCase {
  std::string name;      // table: fault
  std::string expected;  // table: expected reaction
  double onset_s = kFaultOnset_s;
  double end_s = -1.0;  // when the cause goes away (< 0: never)
  double duration_s = 16.0;
  std::function<void(runner::RunSetup&)> modify;  // scenario faults, path, controller config
  // Called every cycle after the controller's step (a controller-side fault hook).
  std::function<void(control::Controller&, const control::Telemetry&, const runner::CycleContext&)>
      on_cycle;
  // Lockstep wall-time wait for a SYNC's feedback. Long by default, so a loaded (or niced) host
  // never fakes a feedback loss; cases that lose feedback on purpose shorten it (each lost frame
  // costs this much wall time).
  std::int64_t feedback_timeout_us = 500000;
  bool write_run_csv =
      true;  // false for soaks (the tip-error-until-stop figure then comes from the summary)
};

struct CycleRecord {
  double t_s;
  control::Mode mode;
  control::Reason reason;
  std::size_t path_index;
  bool drives_enabled;
  double prediction_std_mm;
};

struct FaultOutcome {
  nlohmann::json summary;
  std::vector<CycleRecord> cycles;
  // First change at or after the onset into an unplanned hold, a retract or a fault stop (the
  // planned hold at the goal is no reaction; none: reacted = false).
  bool reacted = false;
  control::Mode reaction_mode = control::Mode::kStartup;
  control::Reason reaction_reason = control::Reason::kNone;
  std::int64_t reaction_cycles = -1;
  // First return to insertion after the reaction (trust restored).
  bool resumed = false;
  double resume_t_s = -1.0;
  std::uint64_t hold_cycles_path_advanced = 0;   // unplanned hold or fault stop, path index moved
  std::uint64_t stop_cycles_drives_enabled = 0;  // fault stop, yet the command enabled the drives
  std::uint64_t limit_violations = 0;            // |q|, |qd| or |tau| above the Med 7 limits
  double max_abs_torque_ratio = 0.0;             // max |tau_j| / limit_j
  double max_prediction_std_mm = 0.0;            // after the onset
  control::TrackerAccounting accounting;         // the controller's, at the end
  // Every 50 ms from the onset, each GP window sample against the simulator's truth at its time
  // stamp (largest position-axis difference): an outlier or a swapped marker inside the window
  // shows here, the tracker's 0.1 mm noise does not.
  double worst_window_error_mm = 0.0;
  // Tip vs truth (run.csv's err_truth_mm) over the insertion up to a fault stop: after it the arm
  // is braked and the error is the target's own breathing.
  double max_tip_error_mm_until_stop = 0.0;
  std::uint64_t window_checks = 0;
  bool limits_respected() const { return limit_violations == 0; }
  double max_tip_error_mm() const {
    return summary["tip_error_vs_truth_mm"]["max"].get<double>();
  }  // whole insertion
  std::string final_state() const { return summary["supervisor_final_state"].get<std::string>(); }
  std::string final_reason() const { return summary["supervisor_final_reason"].get<std::string>(); }
};

// Setup of the fault runs: default scenario, the test-data GP hyperparameters, 2 s approach,
// 0.2 s dwell, 2 cm/s insertion (10 cm in ~5 s).
void make_fault_setup(runner::RunSetup& setup);

FaultOutcome run_fault_case(const FaultCase& c);

// A fault of the simulated nodes, and one of the tracker, starting at the onset; every other
// field keeps the scenario's default until the case sets it.
sim::TimedFault timed_fault(sim::TimedFault::Kind kind);
sim::TrackerFault tracker_fault(sim::TrackerFault::Kind kind);

// The table (markdown), one row per case, printed by the test binary at exit and appended to
// fault_table.md in the working directory.
void add_table_row(const FaultCase& c, const FaultOutcome& o,
                   const std::string& measured_note = "");
void print_table();

}  // namespace needle::fault
