#include "sim_host/display/display_state.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "firmware/control/supervisor.hpp"

namespace needle::display {
namespace {

constexpr std::size_t kTransitionsKept = 8;
constexpr std::size_t kPendingMax = 256;      // > 150 ms of cycles
constexpr double kMatchTolerance_s = 0.0026;  // half a cycle, as the run recorder matches

std::int64_t realtime_ms() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000 + ts.tv_nsec / 1000000;
}

nlohmann::json vec3(const double (&v)[3]) { return nlohmann::json::array({v[0], v[1], v[2]}); }

const char* mode_of(std::uint8_t m) { return control::mode_name(static_cast<control::Mode>(m)); }
const char* reason_of(std::uint8_t r) {
  return control::reason_name(static_cast<control::Reason>(r));
}

}  // namespace

DisplayState::DisplayState(double tracker_rate_hz, double dropout_window_s)
    : tracker_rate_hz_(tracker_rate_hz), dropout_window_s_(dropout_window_s) {}

bool DisplayState::add(const DisplaySample& s) {
  const bool new_run = have_sample_ && s.run != latest_.run;
  if (new_run) {  // the reactive baseline starts from t = 0 again
    pending_.clear();
    tracker_window_.clear();
    accepted_in_window_ = 0;
    have_now_prediction_ = false;
  }
  const bool changed =
      !have_sample_ || new_run || s.mode != latest_.mode || s.reason != latest_.reason;
  if (changed) {
    const std::uint8_t from = have_sample_ && !new_run ? latest_.mode : s.mode;
    transitions_.push_back(
        {++transition_count_, s.cycle, s.run, s.t_s, from, s.mode, s.reason, s.publish_wall_ms});
    if (transitions_.size() > kTransitionsKept) transitions_.pop_front();
    mode_since_t_s_ = s.t_s;
  }
  latest_ = s;
  have_sample_ = true;
  innovation_peak_ = std::max(innovation_peak_, s.innovation);
  step_us_peak_ = std::max(step_us_peak_, s.step_us);

  // The prediction made ~150 ms ago for this sample's time (what the page draws against the
  // measurement), as the run recorder pairs them.
  if (s.prediction_valid && s.gp_ready && pending_.size() < kPendingMax) {
    Prediction p{s.prediction_target_t_s, {}, {}};
    for (int a = 0; a < 3; ++a) {
      p.mean_mm[a] = s.prediction_mm[a];
      p.std_mm[a] = s.prediction_std_mm[a];
    }
    pending_.push_back(p);
  }
  while (!pending_.empty() && pending_.front().target_t_s < s.truth_t_s - kMatchTolerance_s)
    pending_.pop_front();
  if (!pending_.empty() &&
      std::fabs(pending_.front().target_t_s - s.truth_t_s) <= kMatchTolerance_s) {
    now_prediction_ = pending_.front();
    have_now_prediction_ = true;
  }

  tracker_window_.push_back({s.t_s, s.tracker_accepted});
  accepted_in_window_ += s.tracker_accepted;
  while (!tracker_window_.empty() && tracker_window_.front().t_s < s.t_s - dropout_window_s_) {
    accepted_in_window_ -= tracker_window_.front().accepted;
    tracker_window_.pop_front();
  }
  return changed;
}

std::string DisplayState::frame(std::uint64_t ring_dropped) {
  const DisplaySample& s = latest_;
  nlohmann::json f;
  f["run"] = s.run;
  f["cycle"] = s.cycle;
  f["t_s"] = s.t_s;
  f["publish_wall_ms"] = s.publish_wall_ms;
  f["emit_wall_ms"] = realtime_ms();
  f["mode"] = mode_of(s.mode);
  f["reason"] = reason_of(s.reason);
  f["mode_since_t_s"] = mode_since_t_s_;
  f["follow_prediction"] = s.follow_prediction;
  f["err_ref_mm"] = s.err_ref_mm;
  f["err_ref_deg"] = s.err_ref_deg;
  f["err_truth_mm"] = s.err_truth_mm;
  f["err_truth_deg"] = s.err_truth_deg;
  f["depth_mm"] = s.depth_mm;
  f["depth_plan_mm"] = s.depth_plan_mm;
  f["gp_ready"] = s.gp_ready;
  f["measured_mm"] = vec3(s.measured_mm);
  f["truth_motion_mm"] = vec3(s.truth_motion_mm);
  if (have_now_prediction_) {
    f["prediction_mm"] = vec3(now_prediction_.mean_mm);
    f["prediction_std_mm"] = vec3(now_prediction_.std_mm);
  } else {
    f["prediction_mm"] = nullptr;
    f["prediction_std_mm"] = nullptr;
  }
  f["innovation_peak"] = innovation_peak_;
  f["tracking_age_ms"] = static_cast<double>(s.tracking_age_cycles) * 5.0;
  const double span_s = tracker_window_.empty() ? 0.0 : s.t_s - tracker_window_.front().t_s;
  const double expected = span_s * tracker_rate_hz_;
  f["dropout_rate"] =
      expected >= 1.0 ? std::clamp(1.0 - accepted_in_window_ / expected, 0.0, 1.0) : 0.0;
  f["bus"] = {{"ok", !s.bus_off && !s.heartbeat_lost && !s.drive_emergency},
              {"bus_off", s.bus_off},
              {"heartbeat_lost", s.heartbeat_lost},
              {"drive_emergency", s.drive_emergency},
              {"frames_lost", s.frames_lost}};
  f["joint_margin_deg"] = s.joint_margin_deg;
  f["mpc_iterations"] = s.mpc_iterations;
  f["step_us_peak"] = step_us_peak_;
  nlohmann::json tr = nlohmann::json::array();
  for (const Transition& t : transitions_)
    tr.push_back({{"id", t.id},
                  {"run", t.run},
                  {"cycle", t.cycle},
                  {"t_s", t.t_s},
                  {"from", mode_of(t.from)},
                  {"to", mode_of(t.to)},
                  {"reason", reason_of(t.reason)},
                  {"wall_ms", t.wall_ms}});
  f["transitions"] = std::move(tr);
  f["display_dropped"] = ring_dropped;
  innovation_peak_ = 0.0;
  step_us_peak_ = 0.0;
  return f.dump();
}

}  // namespace needle::display
