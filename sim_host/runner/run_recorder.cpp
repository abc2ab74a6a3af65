#include "sim_host/runner/run_recorder.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "firmware/clik/target_motion.hpp"
#include "firmware/gp/pose_coordinates.hpp"
#include "firmware/robot/joint_limits.hpp"
#include "firmware/robot/rotation.hpp"

namespace needle::runner {
namespace {

constexpr double kRadToDeg = 180.0 / robot::kPi;

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = p * static_cast<double>(v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

// The tip where it should be by the truth: the target's noise-free pose composed with the path
// sample of the reference, and this cycle's tip errors against it.
struct TruthComparison {
  gp::Coordinates motion_si;  // target motion from its goal: position [m], rotation vector [rad]
  clik::CartesianReference truth_tip;
  double err_truth_mm;
  double err_truth_deg;
};

TruthComparison compare_with_truth(const control::Telemetry& tel, const robot::Pose& target,
                                   const robot::Pose& goal, const clik::PathSample& sample,
                                   const Eigen::Vector3d& goal_position_m) {
  TruthComparison c;
  c.motion_si.head<3>() = target.position_m - goal.position_m;
  c.motion_si.tail<3>() =
      gp::rotation_vector_deg(target.rotation * goal.rotation.transpose()) * (robot::kPi / 180.0);
  c.truth_tip =
      clik::compose_reference(sample, goal_position_m, c.motion_si, gp::Coordinates::Zero());
  c.err_truth_mm = (tel.tip_position_m - c.truth_tip.position_m).norm() * 1e3;
  c.err_truth_deg =
      robot::orientation_error_rad(c.truth_tip.rotation, tel.tip_rotation).norm() * kRadToDeg;
  return c;
}

// One run.csv row (the columns the constructor's header names).
void write_csv_row(std::ofstream& csv, const control::Telemetry& tel, bool in_insertion,
                   const TruthComparison& truth, double err_ref_mm, double err_ref_deg,
                   const Eigen::Vector3d& gp150, const Eigen::Vector3d& gp150_band_sd,
                   const CycleTiming& timing) {
  csv << tel.t_s << ',' << (in_insertion ? 1 : 0) << ',' << control::mode_name(tel.mode) << ','
      << control::reason_name(tel.reason) << ',' << tel.path_index;
  for (int a = 0; a < 3; ++a)
    csv << ',' << tel.tip_position_m(a) * 1e3 << ',' << tel.reference_position_m(a) * 1e3 << ','
        << truth.truth_tip.position_m(a) * 1e3;
  csv << ',' << err_ref_mm << ',' << err_ref_deg << ',' << truth.err_truth_mm << ','
      << truth.err_truth_deg;
  for (int a = 0; a < 3; ++a) {
    csv << ',' << gp150(a) << ',' << gp150_band_sd(a) << ',' << truth.motion_si(a) * 1e3 << ',';
    if (tel.new_sample)
      csv << tel.last_measurement(a);
    else
      csv << "nan";
  }
  for (int j = 0; j < kJoints; ++j)
    csv << ',' << tel.q_rad(j) << ',' << tel.q_ref_rad(j) << ',' << tel.torque_Nm(j);
  csv << ',' << tel.mpc_iterations << ',' << static_cast<int>(tel.mpc_status) << ','
      << static_cast<int>(tel.clik_status) << ',' << tel.max_abs_innovation << ','
      << timing.compute_us << ',' << timing.lateness_us << '\n';
}

}  // namespace

nlohmann::json RunRecorder::Stat::json() const {
  return {
      {"rms", n ? std::sqrt(sum_sq / static_cast<double>(n)) : 0.0}, {"max", max}, {"samples", n}};
}

RunRecorder::RunRecorder(const std::string& out_dir, const std::vector<clik::PathSample>& path,
                         const Eigen::Vector3d& goal_position_m, const TargetTruth& truth)
    : csv_(out_dir + "/run.csv"), path_(path), goal_position_m_(goal_position_m), truth_(truth) {
  if (!csv_) throw std::runtime_error("cannot write " + out_dir + "/run.csv");
  csv_ << "# needle_insertion run: one row per control cycle; positions in the robot base frame\n";
  csv_ << "t_s,in_insertion,mode,reason,path_index";
  for (const char* a : {"x", "y", "z"})
    csv_ << ",tip_" << a << "_mm,ref_" << a << "_mm,truth_" << a << "_mm";
  csv_ << ",err_ref_mm,err_ref_deg,err_truth_mm,err_truth_deg";
  for (const char* a : {"x", "y", "z"})
    csv_ << ",gp150_" << a << "_mm,gp150_band_sd_" << a << "_mm,motion_truth_" << a << "_mm,meas_"
         << a << "_mm";
  for (int j = 1; j <= kJoints; ++j)
    csv_ << ",q" << j << "_rad,qr" << j << "_rad,tau" << j << "_Nm";
  csv_ << ",mpc_iterations,mpc_status,clik_status,innovation,compute_us,lateness_us\n";
  csv_.precision(9);
}

void RunRecorder::record(const control::Telemetry& tel, double truth_t_s,
                         const CycleTiming& timing) {
  ++cycles_;
  compute_us_.push_back(timing.compute_us);
  max_lateness_us_ = std::max(max_lateness_us_, timing.lateness_us);
  if (timing.deadline_miss) ++deadline_misses_;
  if (!scoring_ && tel.mode == control::Mode::kInsertion) {
    scoring_ = true;
    scoring_start_s_ = tel.t_s;
  }

  // Truth: the target's noise-free pose now, composed with the path sample of the reference.
  const robot::Pose target = truth_.truth_pose(truth_t_s);
  const robot::Pose& goal = truth_.goal();
  const std::size_t index = std::min(tel.reference_path_index, path_.size() - 1);
  const TruthComparison truth =
      compare_with_truth(tel, target, goal, path_[index], goal_position_m_);
  const double err_truth_mm = truth.err_truth_mm;
  const double err_truth_deg = truth.err_truth_deg;
  const double err_ref_mm = tel.tip_error_vs_reference_m * 1e3;
  const double err_ref_deg = tel.tip_error_vs_reference_rad * kRadToDeg;

  // GP: the prediction made 150 ms ago for now (plot), and this cycle's prediction scored
  // against the truth at its target time.
  if (tel.prediction_valid && tel.gp_ready) {
    pending_.push_back({tel.prediction_target_t_s, tel.prediction_150ms.head<3>(),
                        tel.prediction_150ms_band_sd.head<3>()});
    if (scoring_) {
      const robot::Pose future = truth_.truth_pose(tel.prediction_target_t_s);
      const Eigen::Vector3d error_mm =
          tel.prediction_150ms.head<3>() - (future.position_m - goal.position_m) * 1e3;
      gp_mm_.add(error_mm.norm());
      // The displayed band against the truth, per axis (the truth has no tracker noise).
      for (int a = 0; a < 3; ++a)
        band_inside_ += std::fabs(error_mm(a)) <= 2.0 * tel.prediction_150ms_band_sd(a) ? 1 : 0;
      band_checked_ += 3;
    }
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Eigen::Vector3d gp150 = Eigen::Vector3d::Constant(nan),
                  gp150_std = Eigen::Vector3d::Constant(nan);
  while (!pending_.empty() && pending_.front().target_t_s < truth_t_s - 0.0026)
    pending_.pop_front();
  if (!pending_.empty() && std::fabs(pending_.front().target_t_s - truth_t_s) <= 0.0026) {
    gp150 = pending_.front().mean_mm;
    gp150_std = pending_.front().std_mm;
  }

  const bool violation = tel.joint_position_limit || tel.joint_velocity_limit;
  if (violation) ++constraint_violations_;
  if (tel.torque_clipped && tel.mode != control::Mode::kStartup) ++torque_clips_;
  if (scoring_) {
    ref_mm_.add(err_ref_mm);
    ref_deg_.add(err_ref_deg);
    truth_mm_.add(err_truth_mm);
    truth_deg_.add(err_truth_deg);
    mpc_iterations_max_ = std::max(mpc_iterations_max_, tel.mpc_iterations);
  }
  final_mode_ = tel.mode;
  final_reason_ = tel.reason;
  final_goal_distance_mm_ = err_truth_mm;
  if (tel.mode != control::Mode::kHold || !scoring_)
    final_hold_mm_.clear();
  else {
    final_hold_mm_.push_back(err_truth_mm);
    if (final_hold_mm_.size() > kFinalHoldCycles) final_hold_mm_.pop_front();
  }

  if (!csv_enabled_) return;
  write_csv_row(csv_, tel, scoring_, truth, err_ref_mm, err_ref_deg, gp150, gp150_std, timing);
}

nlohmann::json RunRecorder::summary(const nlohmann::json& extra) const {
  nlohmann::json s;
  s["tip_error_vs_reference_mm"] = ref_mm_.json();
  s["tip_error_vs_reference_deg"] = ref_deg_.json();
  s["tip_error_vs_truth_mm"] = truth_mm_.json();
  s["tip_error_vs_truth_deg"] = truth_deg_.json();
  s["gp_prediction_error_150ms_mm"] = gp_mm_.json();
  s["gp_band_2sd_fraction"] =
      band_checked_ > 0 ? static_cast<double>(band_inside_) / static_cast<double>(band_checked_)
                        : 0.0;
  s["cycles"] = cycles_;
  s["deadline_misses"] = deadline_misses_;
  s["cycle_compute_us"] = {
      {"median", percentile(compute_us_, 0.5)},
      {"p99", percentile(compute_us_, 0.99)},
      {"max",
       compute_us_.empty() ? 0.0 : *std::max_element(compute_us_.begin(), compute_us_.end())}};
  s["cycle_lateness_us_max"] = max_lateness_us_;
  s["mpc_iterations_max"] = mpc_iterations_max_;
  s["constraint_violations"] = constraint_violations_;
  s["torque_clipped_cycles"] = torque_clips_;
  s["supervisor_final_state"] = control::mode_name(final_mode_);
  s["supervisor_final_reason"] = control::reason_name(final_reason_);
  s["final_tip_distance_to_goal_mm"] = final_goal_distance_mm_;
  Stat hold;
  for (double e : final_hold_mm_) hold.add(e);
  s["final_hold_tip_to_goal_mm"] = hold.json();  // last 1 s in hold
  s["scoring_start_s"] = scoring_start_s_;
  s["joint_position_limits_deg"] = nlohmann::json::array();
  for (double l : robot::lbr_med7::kPositionLimit_rad)
    s["joint_position_limits_deg"].push_back(l * 180.0 / robot::kPi);
  for (auto it = extra.begin(); it != extra.end(); ++it) s[it.key()] = it.value();
  return s;
}

}  // namespace needle::runner
