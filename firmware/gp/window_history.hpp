#pragma once
// The recent motion as the GP windows hold it, read by age (0 = the newest bin, which may still
// be filling; 1 = the newest complete one) on the tracker clock: the autoregression and the
// prediction stack take their lags and targets from here, so no second copy of the history is
// kept. All six windows share their bins' stamps from the newest end (they accept the same
// samples and differ at most in an oldest bin not yet trimmed), so axis 0 gives the stamps.
#include <array>

#include "firmware/gp/pose_coordinates.hpp"
#include "firmware/gp/sliding_window_gp.hpp"

namespace needle::gp {

class WindowHistory {
 public:
  explicit WindowHistory(const std::array<SlidingWindowGp, kGpOutputs>& axes) : axes_(axes) {}

  int size() const { return axes_[0].size(); }
  double stamp_s(int age) const { return axes_[0].stamp_s(size() - 1 - age); }
  double value(int axis, int age) const {
    const SlidingWindowGp& a = axes_[static_cast<std::size_t>(axis)];
    return a.value(a.size() - 1 - age);
  }
  // A new bin opened with the newest sample (the bin before it is complete).
  bool newest_bin_opened() const { return size() > 1 && axes_[0].count(size() - 1) == 1; }

  // Linear interpolation at t_s between the bins of age >= newest_age, the first `axes` axes.
  // `age` is a search hint carried between calls at decreasing t_s (start at newest_age). False
  // if t_s is outside [stamp of the oldest bin, stamp of newest_age].
  bool at(double t_s, int newest_age, int axes, int& age, Coordinates& out) const {
    const int oldest = size() - 1;
    if (age < newest_age) age = newest_age;
    if (oldest < newest_age || t_s > stamp_s(newest_age) || t_s < stamp_s(oldest)) return false;
    while (age > newest_age && stamp_s(age) < t_s) --age;  // towards newer if t_s grew
    while (age < oldest && stamp_s(age + 1) > t_s) ++age;  // stamp(age + 1) <= t_s <= stamp(age)
    if (age == oldest) {
      for (int i = 0; i < axes; ++i) out(i) = value(i, age);
      return true;
    }
    const double t_new = stamp_s(age);
    const double t_old = stamp_s(age + 1);
    const double f = t_new > t_old ? (t_s - t_old) / (t_new - t_old) : 1.0;
    for (int i = 0; i < axes; ++i)
      out(i) = value(i, age + 1) + f * (value(i, age) - value(i, age + 1));
    return true;
  }

 private:
  const std::array<SlidingWindowGp, kGpOutputs>& axes_;
};

}  // namespace needle::gp
