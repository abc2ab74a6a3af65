#pragma once
// A simulated CiA 402 servo drive (one LBR axis) as a CANopen node: SDO-configurable PDO mapping,
// mode of operation (cyclic synchronous torque 10 or position 8), heartbeat, EMCY, the drive-side
// state machine of firmware/can/cia402_drive.hpp, and E2E checks of every command.
//
// Per SYNC k (lockstep: after the host advanced the plant to t_k) the drive
//   1. actuates the command received since SYNC k-1 (it must carry counter k-1): controlword
//      into the state machine, torque or position target into the plant for [t_k, t_k+1);
//   2. samples the plant and sends TPDO1 and TPDO2 with counter k.
// A command missing for more than kMaxMissedCommands periods in Operation enabled is a fault.
//
// Command integrity (hal/dbc/PROTOCOL.md, "Master identity"): the master writes its session
// identity (0x2010) at start-up; a command whose CRC fails under it (a sender that does not know
// it) is refused, and the second within kUnauthenticatedWindowPeriods is a fault. A SYNC
// repeating the last counter is not acted on twice; one behind it is a second SYNC producer
// (fault). An NMT command that takes the drive out of Operational while its motor is powered
// is a fault (torque off, brake): without PDOs it would otherwise keep its last torque.
//
// Watchdogs on the drive's own clock (on_time, called with or without SYNC): in Operation
// enabled, no SYNC or no accepted command for more than sync_timeout_s / command_timeout_s
// (controller dead, SYNC lost while the master sends a disable) and the master's heartbeat
// lost are faults; a fault takes the torque off and engages the holding brake at once, and
// quick stop and fault reaction progress on this clock too (one step per period without
// SYNC), so the holding brake engages after at most kMaxBrakingCycles periods either way.
#include <cstdint>

#include "firmware/can/cia402.hpp"
#include "firmware/can/cia402_drive.hpp"
#include "firmware/can/pdo_mapping.hpp"
#include "firmware/common/dimensions.hpp"
#include "firmware/robot/joint_limits.hpp"
#include "sim_host/nodes/canopen_node.hpp"
#include "sim_host/nodes/drive_plant.hpp"

namespace needle::sim {

struct DriveParameters {
  double max_torque_Nm = robot::lbr_med7::kTorqueLimit_Nm[0];  // 0x2072 default: A1, the largest
  double position_kp_Nm_rad = 2000.0;                          // CSP: the drive's own position loop
  double position_kd_Nm_s_rad = 60.0;
  double brake_kd_Nm_s_rad = 50.0;  // quick stop / fault reaction damping
  double at_rest_rad_s = 1e-3;
  double period_s = kSamplePeriod_s;  // the SYNC period the drive expects (0x1006)
  // 10 periods without SYNC / without an accepted command in Operation enabled: fault. Long
  // enough for a loaded real-time host's jitter, short against the 150 ms heartbeat timeout.
  double sync_timeout_s = 0.050;
  double command_timeout_s = 0.050;
};

inline constexpr int kMaxMissedCommands = 3;
// EMCY detail bytes of a protocol error (0x8200): a second, different command for one SYNC; a
// command that fails the CRC under the master's identity; a SYNC counter behind the last; an
// NMT command leaving Operational under power.
inline constexpr std::uint8_t kSecondSenderDetail = 0x02;
inline constexpr std::uint8_t kUnauthenticatedCommandDetail = 0x03;
inline constexpr std::uint8_t kSyncOutOfSequenceDetail = 0x04;
inline constexpr std::uint8_t kLeftOperationalDetail = 0x05;
// The second unauthenticated command within this many periods (40 ms) is a fault. One alone is
// counted and tolerated: a corruption the CAN CRC-15 missed (residual error probability
// < 4.7e-11 per corrupted frame) must not stop the arm, but a second sender, which sends every
// period, is stopped within 2 periods, before the 3-period command watchdog.
inline constexpr int kUnauthenticatedWindowPeriods = 8;
// A SYNC counter 1..kSyncBacklog behind the last one cannot come from the one master (its
// counter only advances; lost SYNCs make it jump ahead).
inline constexpr int kSyncBacklog = 8;
// Quick stop brakes with the motor for at most this many periods (100 ms), then the holding
// brake engages whatever the speed; the fault reaction engages the holding brake at once.
inline constexpr int kMaxBrakingCycles = 20;

class DriveNode final : public CanOpenNode {
 public:
  DriveNode(std::uint8_t node, hal::CanPort& port, DrivePlant& plant, DriveParameters parameters);

  const can::cia402::DriveStateMachine& state_machine() const { return machine_; }
  can::cia402::ModeOfOperation mode() const { return mode_; }
  double applied_torque_Nm() const { return applied_torque_Nm_; }
  // The holding brake is engaged (as actuate() sets it on the plant).
  bool brake_engaged() const { return brake_engaged_; }
  // Fault injection (sim_host/sim): the drive faults as if it had detected `emcy_code` itself
  // (Fault reaction, EMCY sent, error register set); a fault reset by the master clears it.
  void inject_fault(std::uint16_t emcy_code, std::uint8_t detail) { fault(emcy_code, detail); }
  // The master identity learned by SDO (0x2010); 0: none yet (every command refused). Kept over
  // NMT resets (volatile, lost at power-off only), so a restarted master's new identity is
  // compared with its predecessor's.
  std::uint32_t session_identity() const { return session_identity_; }
  // Commands refused because their CRC failed under the identity.
  std::uint32_t unauthenticated_commands() const { return unauthenticated_commands_; }

 protected:
  std::uint32_t read_object(std::uint16_t index, std::uint8_t sub, std::uint32_t& value,
                            std::uint8_t& size) override;
  std::uint32_t write_object(std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                             std::uint8_t size) override;
  void on_sync(std::uint8_t counter, double now_s) override;
  bool on_process_data(const can::CanFrame& frame, double now_s) override;
  void on_reset_communication() override;
  void on_reset_application() override;
  void on_master_heartbeat_lost(double now_s) override;
  void on_leave_operational(double now_s) override;
  void on_clock(double now_s) override;
  std::uint32_t device_type() const override { return can::cia402::kDeviceTypeServoDrive; }
  std::uint8_t error_register() const override;

 private:
  struct PdoState {
    const can::PdoMapping* layout;
    std::uint32_t cob_id;  // with bit 31 = invalid
    std::uint8_t transmission_type;
    std::uint8_t count;
    std::uint32_t entries[can::kMaxMappingEntries];
  };
  PdoState* pdo_by_communication(std::uint16_t index);
  PdoState* pdo_by_mapping(std::uint16_t index);
  bool pdo_active(const PdoState& pdo) const;
  void fault(std::uint16_t emcy_code, std::uint8_t detail);
  std::uint32_t write_session_identity(std::uint8_t sub, std::uint32_t value, std::uint8_t size);
  void refuse_unauthenticated(double now_s);
  bool sync_in_sequence(std::uint8_t counter);
  void accept_command(std::uint16_t controlword, double target, std::uint8_t counter);
  void actuate();
  void step_state_machine();

  int joint_;
  DrivePlant& plant_;
  DriveParameters parameters_;
  can::cia402::DriveStateMachine machine_;
  can::cia402::ModeOfOperation mode_ = can::cia402::ModeOfOperation::kNone;
  std::uint16_t max_torque_cNm_ = 0;
  PdoState pdos_[4];  // RPDO1, RPDO2, TPDO1, TPDO2

  std::uint8_t last_sync_ = 0;  // counter of the last SYNC (0: none yet)
  bool have_command_ = false;   // a fresh command for the current period was accepted
  std::uint8_t last_command_counter_ = 0;
  can::CanFrame accepted_frame_{};  // this period's command, as received
  std::uint16_t command_controlword_ = 0;
  double command_target_ = 0.0;  // Nm (CST) or rad (CSP)
  bool commanded_once_ = false;
  int missed_in_row_ = 0;
  int braking_cycles_ = 0;
  double applied_torque_Nm_ = 0.0;
  bool brake_engaged_ = true;
  bool faulted_ = false;
  std::uint32_t session_identity_ = 0;
  std::uint32_t unauthenticated_commands_ = 0;
  double last_unauthenticated_s_ = -1e300;
  // The drive's own clock: last SYNC, last accepted command, last state-machine step.
  double last_sync_s_ = 0.0;
  double last_command_s_ = 0.0;
  double last_step_s_ = 0.0;
};

}  // namespace needle::sim
