#include "firmware/clik/path_window.hpp"

#include "firmware/robot/kinematics.hpp"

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

PathSample held_path_sample(const robot::JointVector& q, const robot::Pose& flange_to_tool) {
  const robot::Pose tool = robot::tool_pose(q, flange_to_tool);
  PathSample s;
  s.q_rad = q;
  s.qd_rad_s.setZero();
  s.qdd_rad_s2.setZero();
  s.tool_position_m = tool.position_m;
  s.tool_rotation = tool.rotation;
  s.tool_velocity_m_s.setZero();
  s.tool_angular_velocity_rad_s.setZero();
  return s;
}

}  // namespace needle::clik
