#include "firmware/clik/path_window.hpp"

namespace needle::clik {

bool fill_path_window(const PathSample* samples, std::size_t count, std::size_t start,
                      PathWindow& window) {
  if (samples == nullptr || count == 0 || start >= count) return false;
  for (std::size_t k = 0; k < window.size(); ++k) {
    const std::size_t index = start + k;
    if (index < count) {
      window[k] = samples[index];
    } else {
      window[k] = samples[count - 1];
      window[k].qd_rad_s.setZero();
      window[k].qdd_rad_s2.setZero();
      window[k].tool_velocity_m_s.setZero();
      window[k].tool_angular_velocity_rad_s.setZero();
    }
  }
  return true;
}

}  // namespace needle::clik
