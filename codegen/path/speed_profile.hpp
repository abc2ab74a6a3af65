#pragma once
// Smooth time laws of the planner.
namespace needle::path {

// Quintic smoothstep S(x) = 10x^3 - 15x^4 + 6x^5 on [0, 1] and its derivatives: S' and S'' vanish
// at both ends (rest to rest, C2 position).
struct Smoothstep {
  double value, first, second;
};
Smoothstep quintic_smoothstep(double x);

// Straight feed of `length_m` at cruise speed v with C2 velocity ramps (velocity follows the
// quintic smoothstep over ramp_s, so acceleration is continuous and jerk is bounded; position is
// C3). duration() is length / v + ramp; ramps shrink when the feed is too short for them.
class FeedProfile {
 public:
  FeedProfile(double length_m, double cruise_speed_m_s, double ramp_s);
  double duration_s() const { return duration_s_; }
  double cruise_speed_m_s() const { return speed_; }
  // Arc length s(t), ds/dt, d2s/dt2; t is clamped to [0, duration].
  double position_m(double t_s) const;
  double speed_m_s(double t_s) const;
  double acceleration_m_s2(double t_s) const;

 private:
  double length_m_, speed_, ramp_s_, duration_s_;
};

}  // namespace needle::path
