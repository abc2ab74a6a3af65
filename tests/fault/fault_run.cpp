#include "tests/fault/fault_run.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "firmware/robot/joint_limits.hpp"
#include "tests/support/default_insertion.hpp"

namespace needle::fault {
namespace {

constexpr double kTs = kSamplePeriod_s;

std::vector<std::string>& table() {
  static std::vector<std::string> rows;
  return rows;
}

bool unplanned_hold_or_stop(control::Mode mode, control::Reason reason) {
  if (mode == control::Mode::kFaultStop) return true;
  return mode == control::Mode::kHold && reason != control::Reason::kInsertionComplete &&
         reason != control::Reason::kRetractDone;
}

}  // namespace

void make_fault_setup(runner::RunSetup& setup) {
  runner::make_setup(test::default_insertion(2.0, 0.2), setup);
}

FaultOutcome run_fault_case(const FaultCase& c) {
  runner::RunSetup setup;
  make_fault_setup(setup);
  if (c.modify) c.modify(setup);
  FaultOutcome out;
  const robot::JointLimits& limits = robot::lbr_med7_limits();
  runner::LoopOptions loop;
  loop.bus = runner::Bus::kInProcess;
  loop.lockstep = true;
  loop.duration_s = c.duration_s;
  std::string dir = c.name;
  for (char& ch : dir)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  loop.out_dir = (std::filesystem::temp_directory_path() / ("needle_fault_" + dir)).string();
  loop.progress = false;
  loop.lockstep_feedback_timeout_us = c.feedback_timeout_us;
  loop.write_run_csv = c.write_run_csv;
  control::Controller& controller = control::controller_instance();
  loop.on_cycle = [&](const control::Telemetry& tel, const runner::CycleContext& ctx) {
    if (c.on_cycle) c.on_cycle(controller, tel, ctx);
    if (ctx.truth_t_s >= c.onset_s && tel.cycle % 10 == 0 && ctx.truth != nullptr) {
      const gp::MotionPredictor& p = controller.predictor();
      // Each axis by its own stamps: an axis holds one bin more until it is trimmed.
      for (int a = 0; a < 3; ++a) {
        for (int i = 0; i < p.axis(a).size(); ++i) {
          const robot::Pose truth =
              ctx.truth->truth_pose(p.axis(a).stamp_s(i));  // tracker time (time_s: phase time)
          const double truth_mm = (truth.position_m(a) - ctx.truth->goal().position_m(a)) * 1e3;
          out.worst_window_error_mm =
              std::fmax(out.worst_window_error_mm, std::fabs(p.axis(a).value(i) - truth_mm));
        }
      }
      ++out.window_checks;
    }
    CycleRecord r{ctx.truth_t_s,
                  tel.mode,
                  tel.reason,
                  tel.path_index,
                  tel.drives_enabled,
                  tel.prediction_valid ? tel.prediction_150ms_std.head<3>().maxCoeff() : 0.0};
    if (!out.cycles.empty()) {
      const CycleRecord& prev = out.cycles.back();
      if (unplanned_hold_or_stop(prev.mode, prev.reason) &&
          unplanned_hold_or_stop(r.mode, r.reason) && r.path_index != prev.path_index)
        ++out.hold_cycles_path_advanced;
    }
    if (r.mode == control::Mode::kFaultStop && tel.drives_enabled) ++out.stop_cycles_drives_enabled;
    if (tel.joints_valid) {
      for (int j = 0; j < kJoints; ++j) {
        if (!(std::fabs(tel.q_rad(j)) <= limits.position_rad(j)) ||
            !(std::fabs(tel.qd_rad_s(j)) <= limits.velocity_rad_s(j)))
          ++out.limit_violations;
      }
    }
    for (int j = 0; j < kJoints; ++j) {
      const double ratio = std::fabs(tel.torque_Nm(j)) / limits.torque_Nm(j);
      if (!(ratio <= 1.0)) ++out.limit_violations;
      if (ratio > out.max_abs_torque_ratio) out.max_abs_torque_ratio = ratio;
    }
    if (ctx.truth_t_s >= c.onset_s)
      out.max_prediction_std_mm = std::fmax(out.max_prediction_std_mm, r.prediction_std_mm);
    out.cycles.push_back(r);
  };
  out.summary = runner::run_closed_loop(setup, loop);
  out.accounting = controller.telemetry().tracker_accounting;
  if (!c.write_run_csv && out.final_state() != "fault_stop")
    out.max_tip_error_mm_until_stop = out.max_tip_error_mm();

  // run.csv: columns by name (header after the '#' comments).
  std::ifstream csv(loop.out_dir + "/run.csv");
  std::string line;
  std::vector<std::string> header;
  auto split = [](const std::string& l) {
    std::vector<std::string> f;
    std::stringstream ss(l);
    std::string x;
    while (std::getline(ss, x, ',')) f.push_back(x);
    return f;
  };
  int col_ins = -1, col_mode = -1, col_err = -1;
  while (std::getline(csv, line)) {
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> f = split(line);
    if (header.empty()) {
      header = f;
      for (std::size_t i = 0; i < f.size(); ++i) {
        if (f[i] == "in_insertion") col_ins = static_cast<int>(i);
        if (f[i] == "mode") col_mode = static_cast<int>(i);
        if (f[i] == "err_truth_mm") col_err = static_cast<int>(i);
      }
      continue;
    }
    if (col_ins < 0 || col_mode < 0 || col_err < 0 || static_cast<int>(f.size()) <= col_err)
      continue;
    if (f[static_cast<std::size_t>(col_mode)] == "fault_stop") break;
    if (f[static_cast<std::size_t>(col_ins)] != "1") continue;
    out.max_tip_error_mm_until_stop =
        std::fmax(out.max_tip_error_mm_until_stop, std::stod(f[static_cast<std::size_t>(col_err)]));
  }

  // Reaction: the first mode change at or after the onset.
  for (std::size_t i = 1; i < out.cycles.size(); ++i) {
    const CycleRecord& r = out.cycles[i];
    if (r.t_s + 1e-9 < c.onset_s) continue;
    const bool reaction =
        unplanned_hold_or_stop(r.mode, r.reason) || r.mode == control::Mode::kRetract;
    if (!out.reacted && reaction && r.mode != out.cycles[i - 1].mode) {
      out.reacted = true;
      out.reaction_mode = r.mode;
      out.reaction_reason = r.reason;
      out.reaction_cycles = static_cast<std::int64_t>(std::llround((r.t_s - c.onset_s) / kTs));
      continue;
    }
    if (out.reacted && !out.resumed && out.reaction_mode == control::Mode::kHold &&
        r.mode == control::Mode::kInsertion) {
      out.resumed = true;
      out.resume_t_s = r.t_s;
    }
  }
  return out;
}

void add_table_row(const FaultCase& c, const FaultOutcome& o, const std::string& note) {
  std::ostringstream row;
  row << "| " << c.name << " | " << c.expected << " | ";
  if (o.reacted) {
    row << control::mode_name(o.reaction_mode) << " (" << control::reason_name(o.reaction_reason)
        << ") after " << o.reaction_cycles << " cycles = " << o.reaction_cycles * 5 << " ms";
    if (o.resumed)
      row << "; resumed at +" << std::llround((o.resume_t_s - c.onset_s) * 1e3) << " ms";
  } else {
    row << "no hold or stop";
  }
  if (!note.empty()) row << "; " << note;
  char err[64];
  std::snprintf(err, sizeof err, "%.3f", o.max_tip_error_mm_until_stop);
  row << " | " << err << " | " << (o.limits_respected() ? "yes" : "NO") << " (max |tau|/limit "
      << std::llround(o.max_abs_torque_ratio * 100) << " %) |";
  table().push_back(row.str());
}

void print_table() {
  if (table().empty()) return;
  std::ostringstream t;
  t << "\n| fault | expected reaction | measured reaction (supervisor mode (reason) after onset) | "
       "max tip error vs truth, insertion until any fault stop [mm] | limits respected |\n"
    << "| --- | --- | --- | --- | --- |\n";
  for (const std::string& r : table()) t << r << '\n';
  std::fputs(t.str().c_str(), stdout);
  std::ofstream("fault_table.md", std::ios::app) << t.str();
}

sim::TimedFault timed_fault(sim::TimedFault::Kind kind) {
  sim::TimedFault f;
  f.kind = kind;
  f.at_s = kFaultOnset_s;
  return f;
}

sim::TrackerFault tracker_fault(sim::TrackerFault::Kind kind) {
  sim::TrackerFault f;
  f.kind = kind;
  f.start_s = kFaultOnset_s;
  return f;
}

}  // namespace needle::fault
