#include "firmware/control/path_progress.hpp"

#include "firmware/clik/path_window.hpp"

namespace needle::control {

bool PathProgress::configure(const clik::PathSample* samples, std::size_t count) {
  if (samples == nullptr || count == 0) return false;
  samples_ = samples;
  count_ = count;
  index_ = 0;
  return true;
}

void fill_held_window(const clik::PathSample& sample, clik::PathWindow& window) {
  for (clik::PathSample& w : window) {
    w = sample;
    w.qd_rad_s.setZero();
    w.qdd_rad_s2.setZero();
    w.tool_velocity_m_s.setZero();
    w.tool_angular_velocity_rad_s.setZero();
  }
}

void PathProgress::step(PathMotion motion, clik::PathWindow& window) {
  if (motion == PathMotion::kForward && index_ + 1 < count_) ++index_;
  if (motion == PathMotion::kReverse && index_ > 0) --index_;
  switch (motion) {
    case PathMotion::kForward:
      clik::fill_path_window(samples_, count_, index_, window);
      break;
    case PathMotion::kHold:
      fill_held_window(samples_[index_], window);
      break;
    case PathMotion::kReverse:
      // Time runs backwards: positions of earlier samples, velocities negated, accelerations
      // unchanged (d^2/dt^2 is even in the direction of time). Before the first sample: rest.
      for (int k = 0; k < kHorizonPoints; ++k) {
        clik::PathSample& w = window[static_cast<std::size_t>(k)];
        const std::size_t kk = static_cast<std::size_t>(k);
        if (kk <= index_) {
          w = samples_[index_ - kk];
          w.qd_rad_s = -w.qd_rad_s;
          w.tool_velocity_m_s = -w.tool_velocity_m_s;
          w.tool_angular_velocity_rad_s = -w.tool_angular_velocity_rad_s;
        } else {
          w = samples_[0];
          w.qd_rad_s.setZero();
          w.qdd_rad_s2.setZero();
          w.tool_velocity_m_s.setZero();
          w.tool_angular_velocity_rad_s.setZero();
        }
      }
      break;
  }
}

}  // namespace needle::control
