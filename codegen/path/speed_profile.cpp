#include "codegen/path/speed_profile.hpp"

#include <algorithm>

namespace needle::path {

Smoothstep quintic_smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  const double x2 = x * x, x3 = x2 * x;
  return Smoothstep{x3 * (10.0 - 15.0 * x + 6.0 * x2), 30.0 * x2 * (1.0 - x) * (1.0 - x),
                    60.0 * x * (1.0 - x) * (1.0 - 2.0 * x)};
}

namespace {
// Integral of the smoothstep: P(x) = 2.5x^4 - 3x^5 + x^6, P(1) = 1/2.
double smoothstep_integral(double x) {
  x = std::clamp(x, 0.0, 1.0);
  const double x4 = x * x * x * x;
  return x4 * (2.5 - 3.0 * x + x * x);
}
}  // namespace

FeedProfile::FeedProfile(double length_m, double cruise_speed_m_s, double ramp_s)
    : length_m_(length_m), speed_(cruise_speed_m_s), ramp_s_(ramp_s) {
  // Each ramp covers v * ramp / 2; without room for a cruise the ramps meet in the middle.
  if (speed_ * ramp_s_ > length_m_) ramp_s_ = length_m_ / speed_;
  duration_s_ = length_m_ / speed_ + ramp_s_;
}

double FeedProfile::position_m(double t) const {
  t = std::clamp(t, 0.0, duration_s_);
  if (t < ramp_s_) return speed_ * ramp_s_ * smoothstep_integral(t / ramp_s_);
  if (t > duration_s_ - ramp_s_)
    return length_m_ - speed_ * ramp_s_ * smoothstep_integral((duration_s_ - t) / ramp_s_);
  return speed_ * ramp_s_ * 0.5 + speed_ * (t - ramp_s_);
}

double FeedProfile::speed_m_s(double t) const {
  t = std::clamp(t, 0.0, duration_s_);
  if (t < ramp_s_) return speed_ * quintic_smoothstep(t / ramp_s_).value;
  if (t > duration_s_ - ramp_s_)
    return speed_ * quintic_smoothstep((duration_s_ - t) / ramp_s_).value;
  return speed_;
}

double FeedProfile::acceleration_m_s2(double t) const {
  t = std::clamp(t, 0.0, duration_s_);
  if (t < ramp_s_) return speed_ / ramp_s_ * quintic_smoothstep(t / ramp_s_).first;
  if (t > duration_s_ - ramp_s_)
    return -speed_ / ramp_s_ * quintic_smoothstep((duration_s_ - t) / ramp_s_).first;
  return 0.0;
}

}  // namespace needle::path
