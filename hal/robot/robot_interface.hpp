#pragma once
// The hardware interface the control loop uses, modelled on ros2_control's SystemInterface:
//   start_up()  ~ on_configure + on_activate of the bus: NMT reset node, boot, SDO configuration,
//   NMT start,
//                 cyclic exchange running (drives still disabled);
//   read()      sends SYNC k and returns the joint states sampled at it, and tracker samples;
//   write()     sends the commands answering SYNC k;
//   request_enable() walks the drives to Operation enabled (or back) over the next cycles;
//   shut_down() disables the drives and stops the nodes;
//   health()    per-node heartbeat age, EMCY, drive states, bus state and every counter.
// Time is the caller's (cycle time): k * Ts in lockstep, the loop's clock in real time.
#include <array>
#include <cstdint>

#include "firmware/can/tracker_assembler.hpp"
#include "firmware/common/dimensions.hpp"
#include "hal/canopen/canopen_master.hpp"
#include "hal/port/can_port.hpp"

namespace needle::hal {

enum class HardwareReturn { kOk, kError };

// After NMT "reset node" at start-up, the nodes' boot-ups are drained for this long (wall clock)
// before "reset communication" and the wait for every boot-up.
inline constexpr std::int64_t kResetNodeSettle_us = 50000;

struct RobotInterfaceConfig {
  MasterConfig master;
  double boot_timeout_s = 5.0;
  // How long read() waits for the feedback of its SYNC. Real time: a fraction of Ts. Lockstep:
  // long, since waiting for the nodes is what keeps the lockstep.
  std::int64_t feedback_timeout_us = 3000;
  double period_s = kSamplePeriod_s;
  int transition_timeout_cycles = 400;  // enable/disable sequences
};

struct JointState {
  std::array<double, kJoints> position_rad{};
  std::array<double, kJoints> velocity_rad_s{};
  std::array<double, kJoints> torque_Nm{};
  std::array<can::cia402::DriveState, kJoints> drive_state{};
  bool complete = false;  // every drive's feedback of this SYNC arrived and passed every check
  std::uint8_t sync_counter = 0;
};

struct RobotHealth {
  BusState bus_state = BusState::kErrorActive;
  PortCounters port;
  MasterCounters master;
  can::TrackerCounters tracker;
  std::array<double, kJoints + 1> heartbeat_age_s{};  // drives 1..7, tracker
  std::array<std::uint16_t, kJoints + 1> last_emcy_code{};
  std::array<std::uint32_t, kJoints + 1> emcy_count{};
  std::array<can::cia402::DriveState, kJoints> drive_state{};
  bool all_nodes_alive = false;
  bool drives_enabled = false;
};

class RobotInterface {
 public:
  RobotInterface(CanPort& port, RobotInterfaceConfig config);

  HardwareReturn start_up();
  HardwareReturn read(double now_s, JointState& state);
  HardwareReturn write(const JointCommand& command);
  bool next_tracker_sample(can::TrackerSample& sample) {
    return master_.pop_tracker_sample(sample);
  }
  void request_enable(bool enable);
  // Resets drive faults (a deliberate decision of the supervisor; faults never reset themselves).
  void acknowledge_faults() { master_.request_fault_reset(); }
  // Runs read/write cycles with zero commands from now_s until every drive is in `state`;
  // returns the cycle time reached. For start-up and shut-down sequences.
  HardwareReturn run_until_drives(can::cia402::DriveState state, double& now_s);
  HardwareReturn shut_down(double& now_s);
  // Bus-off recovery: restart the port, then initialise every node again.
  HardwareReturn recover_bus_off();
  RobotHealth health() const;

  CanOpenMaster& master() { return master_; }

 private:
  CanPort& port_;
  RobotInterfaceConfig config_;
  CanOpenMaster master_;
  bool started_ = false;
};

}  // namespace needle::hal
