#include "sim_host/runner/direct_plant_io.hpp"

#include "hal/robot/can_controller_io.hpp"

namespace needle::runner {

bool DirectPlantIo::begin_cycle(double now_s) {
  while (static_cast<double>(next_sample_) * tracker_period_s_ + tracker_.latency_s() <=
         now_s + 1e-9) {
    const double t = static_cast<double>(next_sample_) * tracker_period_s_;
    const sim::TrackerPose pose = tracker_.pose(t);
    if (!pose.lost)
      buffer_.push_tracker_sample(
          hal::tracker_measurement(pose.position_m, pose.quaternion_wxyz, t, pose.valid));
    ++next_sample_;
  }
  control::JointMeasurements m;
  for (int j = 0; j < kJoints; ++j) {
    const sim::JointMeasurement jm = plant_.read(j);
    m.q_rad(j) = jm.position_rad;
    m.qd_rad_s(j) = jm.velocity_rad_s;
    m.torque_Nm(j) = jm.torque_Nm;
  }
  m.complete = true;
  m.drives_enabled = true;  // direct connection: brakes released, torque follows the command
  buffer_.set_joints(m, true);
  return true;
}

void DirectPlantIo::end_cycle() {
  const control::TorqueCommand& cmd = buffer_.command();
  for (int j = 0; j < kJoints; ++j) {
    plant_.set_brake(j, !cmd.enable);
    plant_.apply_torque(j, cmd.enable ? cmd.torque_Nm(j) : 0.0);
  }
  plant_.advance(period_s_);
}

}  // namespace needle::runner
