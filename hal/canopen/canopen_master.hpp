#pragma once
// The CANopen master of the needle bus (NMT master, SYNC producer, SDO client, PDO exchange,
// heartbeat producer and consumer, EMCY consumer) for seven CiA 402 drives and the tracker.
//
// Start-up (blocking, wall-clock deadlines): reset communication and wait for every boot-up,
// check device types and configure every node by SDO, NMT start. Cycle (time given by the
// caller, so lockstep and real time share the code): begin_cycle() sends SYNC k, await_feedback()
// collects TPDO1/TPDO2 of SYNC k from every drive, send_commands() sends the RPDOs answering k.
// Every received frame is decoded and checked before its content is used; rejected frames,
// stale counters, missing feedback and unexpected traffic are counted, never acted on.
// Each configure_nodes() draws a new session identity (random, never 0), writes it to every drive
// (0x2010) and keys the commands' CRC with it (hal/dbc/PROTOCOL.md, "Master identity").
#include <array>
#include <cstdint>
#include <optional>

#include "firmware/can/cia301.hpp"
#include "firmware/can/cia402.hpp"
#include "firmware/can/codec.hpp"
#include "firmware/can/tracker_assembler.hpp"
#include "firmware/common/dimensions.hpp"
#include "firmware/robot/joint_limits.hpp"
#include "hal/canopen/drive_configuration.hpp"
#include "hal/port/can_port.hpp"

namespace needle::hal {

struct MasterConfig {
  can::cia402::ModeOfOperation mode = can::cia402::ModeOfOperation::kCyclicSynchronousTorque;
  std::uint16_t drive_heartbeat_ms = 50;
  std::uint16_t tracker_heartbeat_ms = 50;
  std::uint16_t master_heartbeat_ms = 50;
  double heartbeat_timeout_factor = 3.0;  // a node is lost after this many of its periods
  double sdo_timeout_s = 0.5;
  int sdo_attempts = 3;
  std::array<double, kJoints> max_torque_Nm = robot::lbr_med7::kTorqueLimit_Nm;
};

struct DriveFeedback {
  double position_rad = 0.0;
  double velocity_rad_s = 0.0;
  double torque_Nm = 0.0;
  std::uint16_t statusword = 0;
  can::cia402::DriveState state = can::cia402::DriveState::kUnknown;
  std::int8_t mode_display = 0;
  std::uint8_t error_register = 0;
  bool motion_fresh = false;  // TPDO1 of the current SYNC arrived and passed every check
  bool status_fresh = false;  // TPDO2 likewise
  std::int64_t receive_time_ns = 0;
  // The last TPDO1 / TPDO2 taken (any SYNC): a later frame with its counter but other content
  // comes from a second sender on the drive's identifier (spoofing, rejects.conflicting).
  can::CanFrame motion_frame{};
  can::CanFrame status_frame{};
  std::uint8_t motion_counter = 0, status_counter = 0;  // their counters (0: none taken yet)
  // Consecutive SYNCs without this drive's status (TPDO2), counted when commands are sent.
  std::uint32_t status_missing_cycles = 0;
};

struct NodeHealth {
  bool heard = false;  // a heartbeat or boot-up arrived since start-up
  can::cia301::NmtState state = can::cia301::NmtState::kBootUp;
  double last_heartbeat_s = 0.0;  // master clock (cycle time) of the last heartbeat
  std::uint32_t unexpected_boots = 0;
  std::uint32_t emcy_count = 0;        // EMCYs with an error code (emergencies)
  std::uint32_t emcy_reset_count = 0;  // "no error" EMCYs (error reset)
  std::uint16_t last_emcy_code = 0;
  std::uint8_t last_error_register = 0;
};

struct MasterCounters {
  can::RejectCounters rejects;   // decode/E2E failures, stale and duplicate feedback
  std::uint64_t unexpected = 0;  // frames a master must never receive (another master?)
  // Of those, frames on the master's own identifiers (SYNC, NMT, RPDOs, SDO requests, its
  // heartbeat): the port never returns the master's own frames, so another sender is on the bus.
  std::uint64_t foreign_commands = 0;
  std::uint64_t missing_feedback = 0;  // TPDOs absent at the feedback deadline
  std::uint64_t sdo_timeouts = 0;
  std::uint64_t sdo_aborts = 0;
  std::uint64_t tracker_overflow = 0;  // samples dropped because read() did not drain them
  std::uint64_t tx_failures = 0;
  std::uint64_t cycles = 0;
};

struct JointCommand {
  std::array<double, kJoints> torque_Nm{};     // cyclic synchronous torque
  std::array<double, kJoints> position_rad{};  // cyclic synchronous position
};

inline constexpr int kTrackerQueue = 16;
// A drive whose status frame of this SYNC is missing keeps the controlword of its last validated
// state for this many SYNCs (the drive itself faults after 3 missed commands, the controller
// stops after 3 incomplete feedbacks); beyond, its state is unknown and it is sent "disable
// voltage". Without this grace one lost TPDO2 disabled a drive mid-insertion (brake on, joint
// stopped, 3 cycles to re-enable): tests/fault/test_fault_bus.cpp, 1 % frame loss.
inline constexpr std::uint32_t kMaxStatusMissingCycles = 3;

class CanOpenMaster {
 public:
  CanOpenMaster(CanPort& port, MasterConfig config);

  // ---- start-up / shut-down (blocking, wall-clock deadlines) --------------------------------
  bool reset_communication_and_wait_boot(double timeout_s);
  bool configure_nodes();
  // The identity of this start-up (0 before configure_nodes()).
  std::uint32_t session_identity() const { return session_identity_; }
  void send_nmt(can::cia301::NmtCommand command, std::uint8_t node = 0);
  bool sdo_write(std::uint8_t node, const SdoWrite& write, std::uint32_t* abort_code = nullptr);
  bool sdo_read(std::uint8_t node, std::uint16_t index, std::uint8_t subindex, std::uint32_t& value,
                std::uint32_t* abort_code = nullptr);

  // ---- cycle ---------------------------------------------------------------------------------
  // SYNC with the next counter; the master's heartbeat when due. now_s: master clock.
  void begin_cycle(double now_s);
  // Handles frames until every drive's TPDO1 and TPDO2 of this SYNC arrived (true) or the
  // timeout passed (false; the missing ones are counted).
  bool await_feedback(std::int64_t timeout_us);
  // RPDOs answering the current SYNC. Controlwords walk each drive toward the wanted state;
  // the command values are used only by drives in Operation enabled (others get 0 / their own
  // position). A non-finite or out-of-limit value is never sent: every drive gets "quick stop"
  // with zero torque instead (latched until set_drive_target()), and it returns false.
  bool send_commands(const JointCommand& command);
  // Handles every frame that arrives within timeout_us (0: only those waiting).
  void pump(std::int64_t timeout_us);

  void set_drive_target(can::cia402::DriveState target) { target_ = target; }
  // Faulted drives stay in Fault until this is called (a supervisor decision, never automatic):
  // the next cycles send the fault-reset edge to every drive in Fault.
  void request_fault_reset() { fault_reset_cycles_ = 4; }
  can::cia402::DriveState drive_target() const { return target_; }
  bool all_drives_in(can::cia402::DriveState state) const;

  // ---- state ---------------------------------------------------------------------------------
  const std::array<DriveFeedback, kJoints>& feedback() const { return feedback_; }
  std::uint8_t sync_counter() const { return sync_counter_; }
  // Takes the oldest tracker sample received; false if none.
  bool pop_tracker_sample(can::TrackerSample& sample);
  const NodeHealth& node_health(std::uint8_t node) const;
  // Age of the last heartbeat of `node` on the master clock; infinity if never heard.
  double heartbeat_age_s(std::uint8_t node) const;
  bool node_lost(std::uint8_t node) const;
  const MasterCounters& counters() const { return counters_; }
  const can::TrackerCounters& tracker_counters() const { return tracker_.counters(); }
  const MasterConfig& config() const { return config_; }
  double now_s() const { return now_s_; }
  CanPort& port() { return port_; }

 private:
  void handle(const ReceivedFrame& rx);
  // One per message kind the master receives.
  void handle_heartbeat(const can::CanFrame& frame);
  void handle_emergency(const can::CanFrame& frame);
  void handle_sdo_response(const can::CanFrame& frame);
  void handle_feedback(const ReceivedFrame& rx, can::MessageKind kind);
  void handle_tracker_frame(const can::CanFrame& frame);
  bool send(const can::CanFrame& frame);
  bool transfer(const can::SdoRequest& request, can::SdoResponse& response);
  NodeHealth& health_of(std::uint8_t node);
  bool write_session_identity();

  CanPort& port_;
  MasterConfig config_;
  can::cia402::DriveState target_ = can::cia402::DriveState::kSwitchOnDisabled;
  std::array<DriveFeedback, kJoints> feedback_{};
  std::array<NodeHealth, kJoints + 1> health_{};  // drives, then the tracker
  NodeHealth no_node_{};
  MasterCounters counters_;
  can::TrackerAssembler tracker_;
  std::array<can::TrackerSample, kTrackerQueue> tracker_queue_{};
  int tracker_head_ = 0, tracker_size_ = 0;
  std::uint8_t sync_counter_ = 0;  // 0: no SYNC sent yet
  std::uint32_t session_identity_ = 0;
  bool fault_reset_phase_ = false;
  int fault_reset_cycles_ = 0;
  double now_s_ = 0.0;
  double next_master_heartbeat_s_ = 0.0;
  std::optional<can::SdoRequest> pending_sdo_;
  std::optional<can::SdoResponse> sdo_answer_;
};

}  // namespace needle::hal
