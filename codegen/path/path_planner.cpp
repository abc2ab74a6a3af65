#include "codegen/path/path_planner.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "codegen/path/inverse_kinematics.hpp"
#include "codegen/path/speed_profile.hpp"
#include "firmware/common/dimensions.hpp"
#include "firmware/robot/dh_parameters.hpp"
#include "firmware/robot/joint_limits.hpp"
#include "firmware/robot/kinematics.hpp"
#include "firmware/robot/pose.hpp"

namespace needle::path {

namespace {

using robot::JointVector;
using robot::Pose;
constexpr double kTs = kSamplePeriod_s;
constexpr double kDeg = robot::kPi / 180.0;
constexpr int kFeedNodes = 11;              // coarse IK nodes along the feed, for candidate ranking
constexpr int kApproachNodes = 41;          // coarse points of the approach quintic
constexpr double kFeedClikGain_1_s = 50.0;  // offline CLIK gain of the feed integration
constexpr int kRk4Substeps = 1;             // RK4 at Ts: local error ~1e-15 m on this smooth feed
constexpr std::size_t kOptimisedCandidates = 6;  // branches refined by optimise_self_motion

struct Candidate {
  double roll_rad = 0.0;
  JointVector q_entry = JointVector::Zero();
  bool reachable = false;
  bool within_limits = false;
  bool nonsingular = false;
  double worst_limit_excess_rad = 0.0;  // how far the worst node leaves the margin band
  int worst_limit_joint = -1;
  double min_sigma = 0.0;
  double quality = -std::numeric_limits<double>::infinity();
};

std::string format(double value, int precision = 4) {
  std::ostringstream out;
  out.precision(precision);
  out << value;
  return out.str();
}

bool finite_positive(double x) { return std::isfinite(x) && x > 0.0; }

std::string validate_intervention(const Intervention& in) {
  if (!in.goal_tip_position_m.allFinite()) return "goal_tip_position_m is not finite";
  if (!in.needle_axis.allFinite() || in.needle_axis.norm() < 1e-6)
    return "needle_axis is not a finite non-zero vector";
  if (!finite_positive(in.insertion_depth_m) || in.insertion_depth_m > 0.3)
    return "insertion_depth_m must be in (0, 0.3] m";
  if (!finite_positive(in.insertion_speed_m_s) || in.insertion_speed_m_s > 0.05)
    return "insertion_speed_m_s must be in (0, 0.05] m/s";
  if (!finite_positive(in.speed_ramp_s) || in.speed_ramp_s > 10.0)
    return "speed_ramp_s must be in (0, 10] s";
  if (!finite_positive(in.approach_duration_s) || in.approach_duration_s > 120.0)
    return "approach_duration_s must be in (0, 120] s";
  if (!std::isfinite(in.dwell_at_entry_s) || in.dwell_at_entry_s < 0.0 ||
      !std::isfinite(in.dwell_at_goal_s) || in.dwell_at_goal_s < 0.0)
    return "dwell times must be finite and >= 0";
  if (!robot::check_position(robot::lbr_med7_limits(), in.home_q_rad).ok())
    return "home_q is outside the joint limits";
  if (!robot::is_valid_pose(in.flange_to_tip, 1e-6))
    return "flange_to_tip is not a rigid transform";
  // The needle cannot go deeper than it is long: the flange would enter the patient.
  if (in.insertion_depth_m >= in.flange_to_tip.position_m.norm())
    return "insertion_depth_m must be shorter than the tool's flange-to-tip length (" +
           std::to_string(in.flange_to_tip.position_m.norm()) + " m)";
  if (in.needle_roll_rad && !std::isfinite(*in.needle_roll_rad)) return "needle_roll is not finite";
  return {};
}

std::string validate_margins(const PlannerMargins& m) {
  if (!std::isfinite(m.position_margin_rad) || m.position_margin_rad < 0.0 ||
      m.position_margin_rad > 0.5)
    return "position margin must be in [0, 0.5] rad";
  if (!finite_positive(m.velocity_fraction) || m.velocity_fraction > 1.0)
    return "velocity_fraction must be in (0, 1]";
  if (!finite_positive(m.acceleration_fraction) || m.acceleration_fraction > 1.0)
    return "acceleration_fraction must be in (0, 1]";
  if (!finite_positive(m.min_singular_value)) return "min_singular_value must be > 0";
  return {};
}

// Worst excess over the margin band |q_j| <= q_max_j - margin (<= 0 inside), and its joint.
double limit_excess(const JointVector& q, double margin_rad, int& joint) {
  const JointVector& limit = robot::lbr_med7_limits().position_rad;
  double worst = -std::numeric_limits<double>::infinity();
  for (int j = 0; j < kJoints; ++j) {
    const double excess = std::abs(q(j)) - (limit(j) - margin_rad);
    if (excess > worst) {
      worst = excess;
      joint = j;
    }
  }
  return worst;
}

std::vector<JointVector> joint_seeds(const Intervention& in) {
  std::vector<JointVector> seeds{in.home_q_rad};
  const double facing = std::atan2(in.goal_tip_position_m.y(), in.goal_tip_position_m.x());
  for (double q2 : {45.0, -45.0})
    for (double q4 : {90.0, -90.0})
      for (double q6 : {45.0, -45.0}) {
        JointVector seed;
        seed << (q2 > 0 ? facing : facing + robot::kPi), q2, 0.0, q4, 0.0, q6, 0.0;
        seed.tail<6>() *= kDeg;
        seed(0) = std::remainder(seed(0), 2.0 * robot::kPi);
        seeds.push_back(seed);
      }
  return seeds;
}

JointVector quintic(const JointVector& from, const JointVector& to, double x, JointVector* qd,
                    JointVector* qdd, double duration_s) {
  const Smoothstep s = quintic_smoothstep(x);
  const JointVector delta = to - from;
  if (qd) *qd = delta * (s.first / duration_s);
  if (qdd) *qdd = delta * (s.second / (duration_s * duration_s));
  return from + delta * s.value;
}

// Ranks one IK branch by the criterion on coarse nodes of the approach and the feed.
Candidate evaluate_candidate(const Intervention& in, const PlannerMargins& m,
                             const Eigen::Vector3d& entry, const Eigen::Vector3d& axis, double roll,
                             const JointVector& seed, bool optimise) {
  Candidate c;
  c.roll_rad = roll;
  const Eigen::Matrix3d rotation = needle_rotation(axis, roll);
  const IkResult at_entry = solve_pose_ik(Pose{rotation, entry}, seed, in.flange_to_tip);
  if (!at_entry.converged) return c;
  JointVector q =
      optimise ? optimise_self_motion(at_entry.q_rad, in.flange_to_tip) : at_entry.q_rad;
  c.q_entry = q;

  std::vector<JointVector> nodes;
  for (int i = 0; i < kApproachNodes; ++i)
    nodes.push_back(
        quintic(in.home_q_rad, c.q_entry, double(i) / (kApproachNodes - 1), nullptr, nullptr, 1.0));
  for (int i = 1; i < kFeedNodes; ++i) {
    const double s = in.insertion_depth_m * double(i) / (kFeedNodes - 1);
    const IkResult node = solve_pose_ik(Pose{rotation, entry + s * axis}, q, in.flange_to_tip);
    if (!node.converged) return c;
    q = node.q_rad;
    nodes.push_back(q);
  }
  c.reachable = true;

  c.worst_limit_excess_rad = -std::numeric_limits<double>::infinity();
  c.min_sigma = std::numeric_limits<double>::infinity();
  c.quality = std::numeric_limits<double>::infinity();
  for (const JointVector& node : nodes) {
    int joint = -1;
    const double excess = limit_excess(node, m.position_margin_rad, joint);
    if (excess > c.worst_limit_excess_rad) {
      c.worst_limit_excess_rad = excess;
      c.worst_limit_joint = joint;
    }
    c.min_sigma = std::min(c.min_sigma, min_singular_value(node, in.flange_to_tip));
    c.quality = std::min(c.quality, configuration_quality(node, in.flange_to_tip));
  }
  c.within_limits = c.worst_limit_excess_rad <= 0.0;
  c.nonsingular = c.min_sigma >= m.min_singular_value;
  return c;
}

// Ranking of candidates: deeper validation stage first, then the criterion (or, for branches
// outside the limits, the smaller excess).
bool better(const Candidate& a, const Candidate& b) {
  const int stage_a = int(a.reachable) + int(a.reachable && a.within_limits) +
                      int(a.within_limits && a.nonsingular);
  const int stage_b = int(b.reachable) + int(b.reachable && b.within_limits) +
                      int(b.within_limits && b.nonsingular);
  if (stage_a != stage_b) return stage_a > stage_b;
  if (stage_a == 1) return a.worst_limit_excess_rad < b.worst_limit_excess_rad;
  if (stage_a == 2) return a.min_sigma > b.min_sigma;
  return a.quality > b.quality;
}

// CLIK right-hand side of the feed: qd = J+ (v_d + K e), exact pseudo-inverse (the path is
// validated away from singularities).
JointVector feed_rate(const JointVector& q, const Pose& desired, const Eigen::Vector3d& velocity,
                      const Pose& tool) {
  const robot::ToolKinematics k = robot::tool_kinematics(q, tool);
  Eigen::Matrix<double, 6, 1> r;
  r.head<3>() = velocity + kFeedClikGain_1_s * (desired.position_m - k.pose.position_m);
  r.tail<3>() = kFeedClikGain_1_s * robot::orientation_error_rad(desired.rotation, k.pose.rotation);
  const robot::Jacobian& j = k.geometric_jacobian;
  return j.transpose() * (j * j.transpose()).ldlt().solve(r);
}

clik::PathSample joint_sample(const JointVector& q, const JointVector& qd, const JointVector& qdd,
                              const Pose& tool) {
  const robot::ToolKinematics k = robot::tool_kinematics(q, tool);
  clik::PathSample s;
  s.q_rad = q;
  s.qd_rad_s = qd;
  s.qdd_rad_s2 = qdd;
  s.tool_position_m = k.pose.position_m;
  s.tool_rotation = k.pose.rotation;
  const Eigen::Matrix<double, 6, 1> twist = k.geometric_jacobian * qd;
  s.tool_velocity_m_s = twist.head<3>();
  s.tool_angular_velocity_rad_s = twist.tail<3>();
  return s;
}

int whole_samples(double duration_s) {
  return static_cast<int>(std::ceil(duration_s / kTs - 1e-9));
}

}  // namespace

const char* phase_name(Phase phase) {
  switch (phase) {
    case Phase::kApproach:
      return "approach";
    case Phase::kDwellAtEntry:
      return "dwell at entry";
    case Phase::kInsertion:
      return "insertion";
    case Phase::kDwellAtGoal:
      return "dwell at goal";
  }
  return "?";
}

const char* plan_error_name(PlanError error) {
  switch (error) {
    case PlanError::kNone:
      return "ok";
    case PlanError::kInvalidInput:
      return "invalid input";
    case PlanError::kUnreachable:
      return "unreachable";
    case PlanError::kBeyondJointLimits:
      return "beyond joint limits";
    case PlanError::kSingular:
      return "through a singularity";
    case PlanError::kVelocityLimit:
      return "velocity limit";
    case PlanError::kAccelerationLimit:
      return "acceleration limit";
    case PlanError::kInaccurate:
      return "inaccurate";
  }
  return "?";
}

Eigen::Matrix3d needle_rotation(const Eigen::Vector3d& axis_in, double roll_rad) {
  const Eigen::Vector3d z = axis_in.normalized();
  // Reference x: base x projected normal to the axis (base y if the axis is close to base x).
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - z.x() * z;
  if (x.norm() < 0.3) x = Eigen::Vector3d::UnitY() - z.y() * z;
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.col(0) = std::cos(roll_rad) * x + std::sin(roll_rad) * y;
  r.col(1) = z.cross(r.col(0));
  r.col(2) = z;
  return r;
}

PlanError validate_path(const PlannedPath& path, const PlannerMargins& m, PathReport& report,
                        std::string& reason) {
  const robot::JointLimits& limits = robot::lbr_med7_limits();
  if (path.samples.empty() || path.samples.size() != path.phases.size()) {
    reason = "path has no samples or phases do not match the samples";
    return PlanError::kInvalidInput;
  }
  if (std::abs(path.sample_period_s - kTs) > 1e-12) {
    reason = "sample period " + format(path.sample_period_s) + " s differs from the firmware's " +
             format(kTs) + " s";
    return PlanError::kInvalidInput;
  }
  report.min_singular_value = std::numeric_limits<double>::infinity();
  report.max_position_ratio = report.max_velocity_ratio = report.max_acceleration_ratio = 0.0;
  report.max_insertion_position_error_m = report.max_insertion_orientation_error_rad = 0.0;
  report.criterion = std::numeric_limits<double>::infinity();
  PlanError first = PlanError::kNone;
  auto refuse = [&](PlanError error, const std::string& why) {
    if (first == PlanError::kNone) {
      first = error;
      reason = why;
    }
  };
  for (std::size_t i = 0; i < path.samples.size(); ++i) {
    const clik::PathSample& s = path.samples[i];
    const double t = double(i) * kTs;
    const std::string where = " at t = " + format(t, 6) + " s (" + phase_name(path.phases[i]) + ")";
    if (!s.q_rad.allFinite() || !s.qd_rad_s.allFinite() || !s.qdd_rad_s2.allFinite() ||
        !robot::is_valid_pose(Pose{s.tool_rotation, s.tool_position_m}, 1e-9)) {
      refuse(PlanError::kInvalidInput, "non-finite or invalid sample" + where);
      continue;
    }
    for (int j = 0; j < kJoints; ++j) {
      const double qr = std::abs(s.q_rad(j)) / limits.position_rad(j);
      const double vr = std::abs(s.qd_rad_s(j)) / limits.velocity_rad_s(j);
      const double ar = std::abs(s.qdd_rad_s2(j)) / limits.acceleration_rad_s2(j);
      report.max_position_ratio = std::max(report.max_position_ratio, qr);
      report.max_velocity_ratio = std::max(report.max_velocity_ratio, vr);
      report.max_acceleration_ratio = std::max(report.max_acceleration_ratio, ar);
      const std::string joint = "A" + std::to_string(j + 1);
      if (std::abs(s.q_rad(j)) > limits.position_rad(j) - m.position_margin_rad)
        refuse(PlanError::kBeyondJointLimits,
               joint + " at " + format(s.q_rad(j) / kDeg) + " deg exceeds its limit " +
                   format(limits.position_rad(j) / kDeg) + " deg minus margin " +
                   format(m.position_margin_rad / kDeg) + " deg" + where);
      if (vr > m.velocity_fraction)
        refuse(PlanError::kVelocityLimit,
               joint + " velocity " + format(s.qd_rad_s(j) / kDeg) + " deg/s exceeds " +
                   format(m.velocity_fraction * 100) + " % of its limit" + where);
      if (ar > m.acceleration_fraction)
        refuse(PlanError::kAccelerationLimit,
               joint + " acceleration " + format(s.qdd_rad_s2(j)) + " rad/s^2 exceeds " +
                   format(m.acceleration_fraction * 100) + " % of its limit" + where);
    }
    const double sigma = min_singular_value(s.q_rad, path.flange_to_tip);
    if (sigma < report.min_singular_value) {
      report.min_singular_value = sigma;
      report.min_singular_value_time_s = t;
    }
    report.criterion =
        std::min(report.criterion, std::min(sigma / 0.1, joint_limit_distance(s.q_rad) / 0.5));
    if (sigma < m.min_singular_value)
      refuse(PlanError::kSingular, "smallest singular value of J " + format(sigma) + " below " +
                                       format(m.min_singular_value) + where);
    if (path.phases[i] == Phase::kInsertion || path.phases[i] == Phase::kDwellAtGoal) {
      const Pose actual = robot::tool_pose(s.q_rad, path.flange_to_tip);
      const double ep = (actual.position_m - s.tool_position_m).norm();
      const double eo = robot::orientation_error_rad(s.tool_rotation, actual.rotation).norm();
      report.max_insertion_position_error_m = std::max(report.max_insertion_position_error_m, ep);
      report.max_insertion_orientation_error_rad =
          std::max(report.max_insertion_orientation_error_rad, eo);
      if (ep > 1e-9 || eo > 1e-9)
        refuse(PlanError::kInaccurate, "fk(q_path) misses the planned pose by " + format(ep) +
                                           " m / " + format(eo) + " rad" + where);
    }
  }
  return first;
}

namespace {

// Every candidate branch (needle roll x joint seed), the best few after self-motion optimisation.
std::vector<Candidate> evaluate_candidates(const Intervention& in, const PlannerMargins& m,
                                           const Eigen::Vector3d& entry,
                                           const Eigen::Vector3d& axis) {
  std::vector<double> rolls;
  if (in.needle_roll_rad) {
    rolls.push_back(*in.needle_roll_rad);
  } else {
    for (int i = 0; i < 12; ++i) rolls.push_back(i * 30.0 * kDeg);
  }
  const std::vector<JointVector> seeds = joint_seeds(in);
  std::vector<Candidate> candidates;
  std::vector<JointVector> candidate_seeds;
  for (double roll : rolls)
    for (const JointVector& seed : seeds) {
      candidates.push_back(evaluate_candidate(in, m, entry, axis, roll, seed, false));
      candidate_seeds.push_back(seed);
    }
  // Self-motion optimisation (the expensive part) for the best few branches only.
  std::vector<std::size_t> order(candidates.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return better(candidates[a], candidates[b]);
  });
  for (std::size_t rank = 0; rank < std::min<std::size_t>(kOptimisedCandidates, order.size());
       ++rank) {
    const std::size_t i = order[rank];
    if (!candidates[i].reachable) break;
    const Candidate optimised =
        evaluate_candidate(in, m, entry, axis, candidates[i].roll_rad, candidate_seeds[i], true);
    if (better(optimised, candidates[i])) candidates[i] = optimised;
  }
  return candidates;
}

// The feasible candidate of best quality; nullptr with result.error and reason set when none is.
const Candidate* choose_candidate(const std::vector<Candidate>& candidates, const PlannerMargins& m,
                                  const Eigen::Vector3d& entry, PlanResult& result) {
  const Candidate* best = nullptr;
  const Candidate* least_violating = nullptr;  // for the limit refusal message
  const Candidate* least_singular = nullptr;
  int feasible = 0;
  for (const Candidate& c : candidates) {
    if (!c.reachable) continue;
    if (!least_violating || c.worst_limit_excess_rad < least_violating->worst_limit_excess_rad)
      least_violating = &c;
    if (!c.within_limits) continue;
    if (!least_singular || c.min_sigma > least_singular->min_sigma) least_singular = &c;
    if (!c.nonsingular) continue;
    ++feasible;
    if (!best || c.quality > best->quality) best = &c;
  }
  result.path.report.feasible_candidates = feasible;
  const double reach_m = (entry - Eigen::Vector3d(0, 0, robot::kLbrMed7Dh[0].d_m)).norm();
  if (!least_violating) {
    result.error = PlanError::kUnreachable;
    result.reason = "no IK solution for the entry/goal poses on any of " +
                    std::to_string(candidates.size()) + " branches (entry tip " + format(reach_m) +
                    " m from the shoulder)";
    return nullptr;
  }
  if (!least_singular) {
    result.error = PlanError::kBeyondJointLimits;
    result.reason = "every IK solution leaves the joint limits: best branch still exceeds A" +
                    std::to_string(least_violating->worst_limit_joint + 1) + " by " +
                    format(least_violating->worst_limit_excess_rad / kDeg) + " deg (limit minus " +
                    format(m.position_margin_rad / kDeg) + " deg margin)";
    return nullptr;
  }
  if (!best) {
    result.error = PlanError::kSingular;
    result.reason =
        "every branch within the limits passes a singularity: best smallest singular value " +
        format(least_singular->min_sigma) + " < " + format(m.min_singular_value);
    return nullptr;
  }
  return best;
}

// Approach (joint-space quintic from home to the entry configuration) and the dwell at entry.
void sample_approach(const Intervention& in, const Candidate& best, PlannedPath& path) {
  const JointVector zero = JointVector::Zero();
  const int approach_steps = whole_samples(in.approach_duration_s);
  const double approach_s = approach_steps * kTs;
  path.report.approach_duration_s = approach_s;
  for (int k = 0; k < approach_steps; ++k) {
    JointVector qd, qdd;
    const JointVector q =
        quintic(in.home_q_rad, best.q_entry, k * kTs / approach_s, &qd, &qdd, approach_s);
    path.samples.push_back(joint_sample(q, qd, qdd, in.flange_to_tip));
    path.phases.push_back(Phase::kApproach);
  }
  const int dwell_entry_steps = std::max(1, whole_samples(in.dwell_at_entry_s));
  clik::PathSample at_entry = joint_sample(best.q_entry, zero, zero, in.flange_to_tip);
  for (int k = 0; k < dwell_entry_steps; ++k) {
    path.samples.push_back(at_entry);
    path.phases.push_back(Phase::kDwellAtEntry);
  }
}

// The feed along the needle axis (CLIK integrated by RK4) and the dwell at the goal.
void sample_feed(const Intervention& in, const Candidate& best, const Eigen::Matrix3d& rotation,
                 PlannedPath& path) {
  const JointVector zero = JointVector::Zero();
  const Eigen::Vector3d& entry = path.entry_position_m;
  const Eigen::Vector3d& axis = path.needle_axis;
  // Round the duration up to whole samples, slowing the cruise speed to keep the depth.
  FeedProfile profile(in.insertion_depth_m, in.insertion_speed_m_s, in.speed_ramp_s);
  const int feed_steps = whole_samples(profile.duration_s());
  {
    const double ramp_s = profile.duration_s() - in.insertion_depth_m / profile.cruise_speed_m_s();
    const double duration_s = feed_steps * kTs;
    profile =
        FeedProfile(in.insertion_depth_m, in.insertion_depth_m / (duration_s - ramp_s), ramp_s);
  }
  path.report.feed_speed_m_s = profile.cruise_speed_m_s();
  path.report.insertion_duration_s = feed_steps * kTs;
  const std::size_t feed_begin = path.samples.size();
  JointVector q = best.q_entry;
  auto desired_at = [&](double t) { return Pose{rotation, entry + profile.position_m(t) * axis}; };
  auto rate_at = [&](const JointVector& qq, double t) {
    return feed_rate(qq, desired_at(t), profile.speed_m_s(t) * axis, in.flange_to_tip);
  };
  for (int k = 1; k <= feed_steps; ++k) {
    const double h = kTs / kRk4Substeps;
    for (int sub = 0; sub < kRk4Substeps; ++sub) {
      const double t = (k - 1) * kTs + sub * h;
      const JointVector k1 = rate_at(q, t);
      const JointVector k2 = rate_at(q + 0.5 * h * k1, t + 0.5 * h);
      const JointVector k3 = rate_at(q + 0.5 * h * k2, t + 0.5 * h);
      const JointVector k4 = rate_at(q + h * k3, t + h);
      q += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    const double t = k * kTs;
    clik::PathSample s;
    s.q_rad = q;
    s.qd_rad_s = k == feed_steps ? zero : rate_at(q, t);
    s.qdd_rad_s2 = zero;  // filled below
    s.tool_position_m = desired_at(t).position_m;
    s.tool_rotation = rotation;
    s.tool_velocity_m_s = profile.speed_m_s(t) * axis;
    s.tool_angular_velocity_rad_s.setZero();
    path.samples.push_back(s);
    path.phases.push_back(k == feed_steps ? Phase::kDwellAtGoal : Phase::kInsertion);
  }
  // qdd of the feed: central differences of qd (second order; qd is the exact ODE rate).
  for (std::size_t i = feed_begin; i + 1 < path.samples.size(); ++i)
    path.samples[i].qdd_rad_s2 =
        (path.samples[i + 1].qd_rad_s - path.samples[i - 1].qd_rad_s) / (2.0 * kTs);
  const int dwell_goal_steps = whole_samples(in.dwell_at_goal_s);
  const clik::PathSample at_goal = path.samples.back();
  for (int k = 0; k < dwell_goal_steps; ++k) {
    path.samples.push_back(at_goal);
    path.phases.push_back(Phase::kDwellAtGoal);
  }
}

}  // namespace

PlanResult plan_path(const Intervention& in, const PlannerMargins& m) {
  PlanResult result;
  std::string why = validate_intervention(in);
  if (why.empty()) why = validate_margins(m);
  if (!why.empty()) {
    result.error = PlanError::kInvalidInput;
    result.reason = why;
    return result;
  }
  const Eigen::Vector3d axis = in.needle_axis.normalized();
  const Eigen::Vector3d goal = in.goal_tip_position_m;
  const Eigen::Vector3d entry = goal - in.insertion_depth_m * axis;

  // 1. Candidate branches, ranked by the criterion.
  const std::vector<Candidate> candidates = evaluate_candidates(in, m, entry, axis);
  result.path.report.candidates = static_cast<int>(candidates.size());
  const Candidate* best = choose_candidate(candidates, m, entry, result);
  if (best == nullptr) return result;

  // 2. Sample the chosen path.
  PlannedPath& path = result.path;
  path.sample_period_s = kTs;
  path.goal_position_m = goal;
  path.entry_position_m = entry;
  path.needle_axis = axis;
  path.flange_to_tip = in.flange_to_tip;
  path.report.needle_roll_rad = best->roll_rad;
  sample_approach(in, *best, path);
  sample_feed(in, *best, needle_rotation(axis, best->roll_rad), path);

  // 3. Validate the sampled path (the ranking used coarse nodes).
  result.error = validate_path(path, m, path.report, result.reason);
  return result;
}

}  // namespace needle::path
