#include "hal/robot/can_controller_io.hpp"

#include <Eigen/Geometry>

namespace needle::hal {

std::uint64_t frames_lost(const RobotHealth& h) {
  return h.master.missing_feedback + h.master.rejects.total() + h.master.tracker_overflow +
         h.master.tx_failures + h.port.rx_dropped + h.port.tx_would_block + h.port.tx_no_buffers +
         h.port.tx_errors + h.tracker.incomplete;
}

control::TrackerMeasurement tracker_measurement(const std::array<double, 3>& p,
                                                const std::array<double, 4>& q_wxyz, double t_s,
                                                bool valid) {
  control::TrackerMeasurement m;
  m.t_s = t_s;
  m.position_m = Eigen::Vector3d(p[0], p[1], p[2]);
  m.rotation = Eigen::Quaterniond(q_wxyz[0], q_wxyz[1], q_wxyz[2], q_wxyz[3])
                   .normalized()
                   .toRotationMatrix();
  m.valid = valid;
  return m;
}

bool CanControllerIo::begin_cycle(double now_s) {
  JointState state;
  const bool fresh = robot_.read(now_s, state) == HardwareReturn::kOk;
  health_ = robot_.health();
  control::JointMeasurements m;
  for (int j = 0; j < kJoints; ++j) {
    const auto i = static_cast<std::size_t>(j);
    m.q_rad(j) = state.position_rad[i];
    m.qd_rad_s(j) = state.velocity_rad_s[i];
    m.torque_Nm(j) = state.torque_Nm[i];
  }
  m.complete = state.complete;
  m.drives_enabled = health_.drives_enabled;
  m.drive_states_known = true;
  for (int j = 0; j < kJoints; ++j)
    m.drive_state[j] = health_.drive_state[static_cast<std::size_t>(j)];
  buffer_.set_joints(m, fresh);
  take_tracker_samples();
  judge_bus_health();
  return fresh;
}

void CanControllerIo::take_tracker_samples() {
  can::TrackerSample s;
  while (robot_.next_tracker_sample(s)) {
    // Unwrap the 32-bit microsecond stamp.
    if (!have_stamp_)
      stamp_s_ = s.timestamp_us * 1e-6;
    else
      stamp_s_ +=
          static_cast<double>(static_cast<std::uint32_t>(s.timestamp_us - last_stamp_us_)) * 1e-6;
    have_stamp_ = true;
    last_stamp_us_ = s.timestamp_us;
    buffer_.push_tracker_sample(
        tracker_measurement(s.position_m, s.quaternion_wxyz, stamp_s_, s.pose_valid));
  }
}

void CanControllerIo::judge_bus_health() {
  control::BusHealth bh;
  bh.bus_off = health_.bus_state == BusState::kBusOff;
  bh.heartbeat_lost = !health_.all_nodes_alive;
  bh.rogue_sender = health_.master.rejects.conflicting > 0 ||
                    health_.tracker.rejects.conflicting > 0 || health_.master.foreign_commands > 0;
  std::uint32_t emcy = 0;
  for (int n = 0; n <= kJoints; ++n)
    emcy += health_.emcy_count[static_cast<std::size_t>(n)];  // drives and the tracker
  bh.drive_emergency = emcy > emcy_seen_;
  emcy_seen_ = emcy;
  bh.frames_lost = frames_lost(health_);
  bh.command_not_sent = command_not_sent_;
  bus_health_ = bh;
  buffer_.set_health(bh);
}

void CanControllerIo::end_cycle() {
  const control::TorqueCommand& cmd = buffer_.command();
  if (cmd.enable != enable_requested_) {
    robot_.request_enable(cmd.enable);
    enable_requested_ = cmd.enable;
  }
  JointCommand jc;
  for (int j = 0; j < kJoints; ++j) jc.torque_Nm[static_cast<std::size_t>(j)] = cmd.torque_Nm(j);
  command_not_sent_ = robot_.write(jc) != HardwareReturn::kOk;  // the supervisor stops next cycle
}

}  // namespace needle::hal
