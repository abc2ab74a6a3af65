#pragma once
// Offline needle path planner: approach from home to the entry pose, a straight 10 cm feed to
// the goal with the orientation held, sampled at kSamplePeriod_s for the firmware's CLIK.
//
// Geometry: the needle (tool) frame's z axis is the needle axis, pointing from hub to tip; the
// rotation about it (roll) is free for a round needle and becomes part of the redundancy.
//
// Redundancy (elbow / null space) criterion: among the candidate IK branches (needle roll in 30
// deg steps unless fixed, times joint-space seeds) each entry configuration is first moved along
// its self-motion manifold uphill on ln det(J J^T) - 4 mean((q/q_max)^2) (optimise_self_motion),
// and the candidate that maximises the worst value over the whole path (approach and insertion)
// of m(q) = min(sigma_min(J) / 0.1, d_lim(q) / 0.5), d_lim = min_j (1 - |q_j| / q_max_j),
// is chosen: the path whose worst point is farthest from both singularities and joint limits.
//
// Timing: approach = joint-space quintic (rest to rest, C2); dwell; feed with C2 velocity ramps
// (speed_profile.hpp) integrated by CLIK with RK4 (q_path exact to ~1e-12 m); dwell at the goal.
// Durations are rounded up to whole samples (the feed speed drops accordingly, by < 0.1 %).
#include <cstdint>
#include <string>
#include <vector>

#include "codegen/path/intervention.hpp"
#include "firmware/clik/clik_types.hpp"

namespace needle::path {

enum class Phase : std::uint8_t {
  kApproach = 0,
  kDwellAtEntry = 1,
  kInsertion = 2,
  kDwellAtGoal = 3
};
const char* phase_name(Phase phase);

enum class PlanError : std::uint8_t {
  kNone,
  kInvalidInput,
  kUnreachable,        // no IK solution for the entry or goal pose (any branch)
  kBeyondJointLimits,  // solutions exist, but every one leaves the position limits (with margin)
  kSingular,           // every feasible path comes closer to a singularity than the threshold
  kVelocityLimit,      // approach too short / feed too fast for the velocity limits (with margin)
  kAccelerationLimit,
  kInaccurate,  // the sampled joint path misses the planned pose (should never happen)
};
const char* plan_error_name(PlanError error);

struct PathReport {
  double min_singular_value = 0.0;  // over all samples
  double min_singular_value_time_s = 0.0;
  double max_position_ratio = 0.0;  // max |q_j| / q_max_j
  double max_velocity_ratio = 0.0;  // max |qd_j| / qd_max_j
  double max_acceleration_ratio = 0.0;
  double max_insertion_position_error_m = 0.0;  // |fk(q_path) - planned| on the feed
  double max_insertion_orientation_error_rad = 0.0;
  double criterion = 0.0;  // worst m(q) over the path (the maximised redundancy criterion)
  double needle_roll_rad = 0.0;
  double feed_speed_m_s = 0.0;
  double approach_duration_s = 0.0;
  double insertion_duration_s = 0.0;
  int candidates = 0;
  int feasible_candidates = 0;
};

struct PlannedPath {
  double sample_period_s = 0.0;
  Eigen::Vector3d goal_position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d entry_position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d needle_axis = Eigen::Vector3d::UnitZ();
  robot::Pose flange_to_tip{Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()};
  std::vector<clik::PathSample> samples;
  std::vector<Phase> phases;  // one per sample
  PathReport report;
};

struct PlanResult {
  PlanError error = PlanError::kNone;
  std::string reason;  // human-readable, names the offending joint / time / value
  PlannedPath path;
  bool ok() const { return error == PlanError::kNone; }
};

PlanResult plan_path(const Intervention& intervention,
                     const PlannerMargins& margins = PlannerMargins{});

// Needle-tip rotation with z along `axis` and the given roll about it (x = base x projected
// into the plane normal to the axis, or base y when the axis is vertical-ish... see .cpp).
Eigen::Matrix3d needle_rotation(const Eigen::Vector3d& axis, double roll_rad);

// Checks a sampled path against the limits and margins; fills `report`. Used by plan_path and
// by the path-file loader (a loaded file is re-validated before use).
PlanError validate_path(const PlannedPath& path, const PlannerMargins& margins, PathReport& report,
                        std::string& reason);

}  // namespace needle::path
