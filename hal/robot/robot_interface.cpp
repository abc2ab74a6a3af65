#include "hal/robot/robot_interface.hpp"

#include "firmware/can/bus_layout.hpp"

namespace needle::hal {

using can::cia402::DriveState;

RobotInterface::RobotInterface(CanPort& port, RobotInterfaceConfig config)
    : port_(port), config_(config), master_(port, config.master) {}

HardwareReturn RobotInterface::start_up() {
  started_ = false;
  master_.set_drive_target(DriveState::kSwitchOnDisabled);
  // Reset every node's application first: a drive left in Operation enabled by a controller that
  // died (and whose heartbeat loss it did not see) refuses its configuration (SDO abort
  // 0x08000022 on the mode of operation); after the reset it is disabled, braked, at power-on.
  master_.send_nmt(can::cia301::NmtCommand::kResetNode, 0);
  master_.pump(kResetNodeSettle_us);
  if (!master_.reset_communication_and_wait_boot(config_.boot_timeout_s))
    return HardwareReturn::kError;
  if (!master_.configure_nodes()) return HardwareReturn::kError;
  master_.send_nmt(can::cia301::NmtCommand::kStart, 0);
  started_ = true;
  return HardwareReturn::kOk;
}

HardwareReturn RobotInterface::read(double now_s, JointState& state) {
  if (!started_) return HardwareReturn::kError;
  master_.begin_cycle(now_s);
  const bool complete = master_.await_feedback(config_.feedback_timeout_us);
  const auto& feedback = master_.feedback();
  for (int j = 0; j < kJoints; ++j) {
    const auto i = static_cast<std::size_t>(j);
    state.position_rad[i] = feedback[i].position_rad;
    state.velocity_rad_s[i] = feedback[i].velocity_rad_s;
    state.torque_Nm[i] = feedback[i].torque_Nm;
    state.drive_state[i] = feedback[i].status_fresh ? feedback[i].state : DriveState::kUnknown;
  }
  state.complete = complete;
  state.sync_counter = master_.sync_counter();
  return complete ? HardwareReturn::kOk : HardwareReturn::kError;
}

HardwareReturn RobotInterface::write(const JointCommand& command) {
  if (!started_) return HardwareReturn::kError;
  return master_.send_commands(command) ? HardwareReturn::kOk : HardwareReturn::kError;
}

void RobotInterface::request_enable(bool enable) {
  master_.set_drive_target(enable ? DriveState::kOperationEnabled : DriveState::kSwitchOnDisabled);
}

HardwareReturn RobotInterface::run_until_drives(DriveState wanted, double& now_s) {
  JointState state;
  JointCommand zero;
  for (int cycle = 0; cycle < config_.transition_timeout_cycles; ++cycle) {
    const bool fresh = read(now_s, state) == HardwareReturn::kOk;
    write(zero);  // every SYNC is answered, also the last one
    now_s += config_.period_s;
    if (fresh && master_.all_drives_in(wanted)) return HardwareReturn::kOk;
  }
  return HardwareReturn::kError;
}

HardwareReturn RobotInterface::shut_down(double& now_s) {
  request_enable(false);
  const HardwareReturn disabled = run_until_drives(DriveState::kSwitchOnDisabled, now_s);
  master_.send_nmt(can::cia301::NmtCommand::kEnterPreOperational, 0);
  started_ = false;
  return disabled;
}

HardwareReturn RobotInterface::recover_bus_off() {
  if (!port_.restart()) return HardwareReturn::kError;
  return start_up();
}

RobotHealth RobotInterface::health() const {
  RobotHealth h;
  h.bus_state = port_.bus_state();
  h.port = port_.counters();
  h.master = master_.counters();
  h.tracker = master_.tracker_counters();
  bool alive = true;
  for (int n = 0; n <= kJoints; ++n) {
    const std::uint8_t node = n < kJoints ? can::node_of_joint(n) : can::kTrackerNode;
    const auto i = static_cast<std::size_t>(n);
    h.heartbeat_age_s[i] = master_.heartbeat_age_s(node);
    h.last_emcy_code[i] = master_.node_health(node).last_emcy_code;
    h.emcy_count[i] = master_.node_health(node).emcy_count;
    alive = alive && !master_.node_lost(node);
  }
  h.all_nodes_alive = alive;
  bool enabled = true;
  for (int j = 0; j < kJoints; ++j) {
    const auto& fb = master_.feedback()[static_cast<std::size_t>(j)];
    h.drive_state[static_cast<std::size_t>(j)] = fb.state;
    enabled = enabled && fb.state == DriveState::kOperationEnabled;
  }
  h.drives_enabled = enabled;
  return h;
}

}  // namespace needle::hal
