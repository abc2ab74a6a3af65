#include "sim_host/nodes/drive_node.hpp"

#include <algorithm>
#include <cmath>

#include "firmware/can/bus_layout.hpp"
#include "firmware/can/e2e.hpp"

namespace needle::sim {

namespace sdo = can::cia301::sdo;
namespace od301 = can::cia301::od;
namespace od402 = can::cia402::od;
using can::cia402::DriveState;
using can::cia402::ModeOfOperation;

DriveNode::DriveNode(std::uint8_t node, hal::CanPort& port, DrivePlant& plant,
                     DriveParameters parameters)
    : CanOpenNode(node, port),
      joint_(can::joint_of_node(node)),
      plant_(plant),
      parameters_(parameters) {
  on_reset_application();
  on_reset_communication();
}

void DriveNode::on_reset_application() {
  machine_ = can::cia402::DriveStateMachine{};
  machine_.power_on();
  mode_ = ModeOfOperation::kNone;
  max_torque_cNm_ =
      static_cast<std::uint16_t>(std::lround(parameters_.max_torque_Nm / can::scale::kTorque_Nm));
  faulted_ = false;
  applied_torque_Nm_ = 0.0;
  brake_engaged_ = true;
  plant_.apply_torque(joint_, 0.0);
  plant_.set_brake(joint_, true);
}

void DriveNode::on_reset_communication() {
  const can::PdoMapping* layouts[4] = {&can::pdo::kTorqueCommand, &can::pdo::kPositionCommand,
                                       &can::pdo::kMotionFeedback, &can::pdo::kStatusFeedback};
  for (int i = 0; i < 4; ++i) {
    PdoState& p = pdos_[i];
    p.layout = layouts[i];
    // Power-on defaults of the predefined connection set: COB-IDs valid, mapping empty, so no
    // PDO runs until the master has written the mapping.
    p.cob_id = layouts[i]->cob_base + node();
    p.transmission_type = 1;
    p.count = 0;
    std::fill(std::begin(p.entries), std::end(p.entries), 0u);
  }
  last_sync_ = 0;
  have_command_ = commanded_once_ = false;
  missed_in_row_ = 0;
}

std::uint8_t DriveNode::error_register() const { return faulted_ ? 0x01 : 0x00; }

DriveNode::PdoState* DriveNode::pdo_by_communication(std::uint16_t index) {
  for (PdoState& p : pdos_)
    if (p.layout->communication_index == index) return &p;
  return nullptr;
}
DriveNode::PdoState* DriveNode::pdo_by_mapping(std::uint16_t index) {
  for (PdoState& p : pdos_)
    if (p.layout->mapping_index == index) return &p;
  return nullptr;
}

bool DriveNode::pdo_active(const PdoState& p) const {
  if ((p.cob_id & od301::kPdoCobIdInvalid) != 0) return false;
  if (p.count != p.layout->entry_count) return false;
  for (int i = 0; i < p.count; ++i)
    if (p.entries[i] != p.layout->entries[i]) return false;
  return true;
}

std::uint32_t DriveNode::read_object(std::uint16_t index, std::uint8_t sub, std::uint32_t& value,
                                     std::uint8_t& size) {
  if (PdoState* p = pdo_by_communication(index)) {
    if (sub == 0) {
      value = 2;
      size = 1;
      return 0;
    }
    if (sub == od301::kPdoCobIdSub) {
      value = p->cob_id;
      size = 4;
      return 0;
    }
    if (sub == od301::kPdoTransmissionTypeSub) {
      value = p->transmission_type;
      size = 1;
      return 0;
    }
    return sdo::kAbortNoSubindex;
  }
  if (PdoState* p = pdo_by_mapping(index)) {
    if (sub == 0) {
      value = p->count;
      size = 1;
      return 0;
    }
    if (sub <= can::kMaxMappingEntries) {
      value = p->entries[sub - 1];
      size = 4;
      return 0;
    }
    return sdo::kAbortNoSubindex;
  }
  if (index == od402::kMasterSessionIdentity)
    return sdo::kAbortWriteOnly;  // a secret read back is none
  if (sub != 0)
    return index == od301::kConsumerHeartbeatTime
               ? CanOpenNode::read_object(index, sub, value, size)
               : sdo::kAbortNoSubindex;
  switch (index) {
    case od301::kSyncCounterOverflow:
      value = can::cia301::kSyncCounterOverflow;
      size = 1;
      return 0;
    case od402::kModesOfOperation:
      value = static_cast<std::uint8_t>(mode_);
      size = 1;
      return 0;
    case od402::kModesOfOperationDisplay:
      value = static_cast<std::uint8_t>(mode_);
      size = 1;
      return 0;
    case od402::kStatusword:
      value = machine_.statusword();
      size = 2;
      return 0;
    case od402::kMaxTorqueCentiNm:
      value = max_torque_cNm_;
      size = 2;
      return 0;
    case od402::kPositionActualMicroRad:
      value = static_cast<std::uint32_t>(static_cast<std::int32_t>(
          std::lround(plant_.read(joint_).position_rad / can::scale::kPosition_rad)));
      size = 4;
      return 0;
    default:
      return CanOpenNode::read_object(index, sub, value, size);
  }
}

std::uint32_t DriveNode::write_object(std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                      std::uint8_t size) {
  const bool pre_operational = nmt_state() == can::cia301::NmtState::kPreOperational;
  if (PdoState* p = pdo_by_communication(index)) {
    if (sub == 0) return sdo::kAbortReadOnly;
    if (sub == od301::kPdoCobIdSub) {
      if (size != 4) return sdo::kAbortLengthMismatch;
      const bool enabling = (value & od301::kPdoCobIdInvalid) == 0;
      // The needle drives keep the predefined COB-IDs; a valid PDO must be disabled first.
      if ((value & 0x7FF) != p->layout->cob_base + node()) return sdo::kAbortValueRange;
      if (enabling && (p->cob_id & od301::kPdoCobIdInvalid) == 0 && value != p->cob_id)
        return sdo::kAbortValueRange;
      p->cob_id = value & (od301::kPdoCobIdInvalid | 0x7FF);
      return 0;
    }
    if (sub == od301::kPdoTransmissionTypeSub) {
      if (size != 1) return sdo::kAbortLengthMismatch;
      if (value != od301::kTransmissionSyncEvery)
        return sdo::kAbortValueRange;  // synchronous, every SYNC
      p->transmission_type = static_cast<std::uint8_t>(value);
      return 0;
    }
    return sdo::kAbortNoSubindex;
  }
  if (PdoState* p = pdo_by_mapping(index)) {
    if (!pre_operational) return sdo::kAbortDeviceState;
    if ((p->cob_id & od301::kPdoCobIdInvalid) == 0)
      return sdo::kAbortDeviceState;  // disable the PDO first
    if (sub == 0) {
      if (size != 1) return sdo::kAbortLengthMismatch;
      if (value > p->layout->entry_count) return sdo::kAbortPdoLengthExceeded;
      for (std::uint32_t i = 0; i < value; ++i) {
        if (p->entries[i] != p->layout->entries[i])
          return sdo::kAbortCannotMap;  // only the codec's layout
      }
      p->count = static_cast<std::uint8_t>(value);
      return 0;
    }
    if (sub > can::kMaxMappingEntries) return sdo::kAbortNoSubindex;
    if (size != 4) return sdo::kAbortLengthMismatch;
    if (p->count != 0) return sdo::kAbortDeviceState;  // CiA 301: set sub 0 to 0 before remapping
    p->entries[sub - 1] = value;
    return 0;
  }
  if (index == od402::kMasterSessionIdentity) return write_session_identity(sub, value, size);
  if (index == od402::kModesOfOperation) {
    if (sub != 0) return sdo::kAbortNoSubindex;
    if (size != 1) return sdo::kAbortLengthMismatch;
    const auto mode = static_cast<std::int8_t>(value);
    if (mode != static_cast<std::int8_t>(ModeOfOperation::kCyclicSynchronousTorque) &&
        mode != static_cast<std::int8_t>(ModeOfOperation::kCyclicSynchronousPosition)) {
      return sdo::kAbortValueRange;
    }
    if (machine_.follows_command()) return sdo::kAbortDeviceState;  // no mode change under power
    mode_ = static_cast<ModeOfOperation>(mode);
    return 0;
  }
  if (index == od402::kMaxTorqueCentiNm) {
    if (sub != 0) return sdo::kAbortNoSubindex;
    if (size != 2) return sdo::kAbortLengthMismatch;
    if (value * can::scale::kTorque_Nm > parameters_.max_torque_Nm + 1e-9)
      return sdo::kAbortValueRange;
    max_torque_cNm_ = static_cast<std::uint16_t>(value);
    return 0;
  }
  if (index == od301::kSyncCounterOverflow) {
    if (size != 1) return sdo::kAbortLengthMismatch;
    return value == can::cia301::kSyncCounterOverflow ? 0 : sdo::kAbortValueRange;
  }
  if (index == od402::kStatusword || index == od402::kModesOfOperationDisplay ||
      index == od402::kPositionActualMicroRad) {
    return sdo::kAbortReadOnly;
  }
  return CanOpenNode::write_object(index, sub, value, size);
}

std::uint32_t DriveNode::write_session_identity(std::uint8_t sub, std::uint32_t value,
                                                std::uint8_t size) {
  if (sub != 0) return sdo::kAbortNoSubindex;
  if (size != 4) return sdo::kAbortLengthMismatch;
  if (nmt_state() != can::cia301::NmtState::kPreOperational) return sdo::kAbortDeviceState;
  // 0 is "none"; an identity with the seed of the one held would let the previous master's
  // commands pass: the master draws another.
  if (value == 0) return sdo::kAbortValueRange;
  if (session_identity_ != 0 &&
      can::e2e::identity_seed(value) == can::e2e::identity_seed(session_identity_)) {
    return sdo::kAbortValueRange;
  }
  session_identity_ = value;
  return 0;
}

void DriveNode::refuse_unauthenticated(double now_s) {
  counters_.rejects.count(can::CodecStatus::kBadCrc);
  ++unauthenticated_commands_;
  if (now_s - last_unauthenticated_s_ <=
      kUnauthenticatedWindowPeriods * parameters_.period_s + 1e-9) {
    fault(can::cia301::emcy::kProtocolError, kUnauthenticatedCommandDetail);
  }
  last_unauthenticated_s_ = now_s;
}

bool DriveNode::on_process_data(const can::CanFrame& frame, double now_s) {
  const bool torque_frame = can::classify(frame.id).kind == can::MessageKind::kDriveTorqueCommand;
  const PdoState& pdo = pdos_[torque_frame ? 0 : 1];
  if (!pdo_active(pdo)) {
    counters_.rejects.count(
        can::CodecStatus::kWrongKind);  // a PDO this drive was not configured for
    return true;
  }
  std::uint16_t controlword = 0;
  double target = 0.0;
  std::uint8_t counter = 0;
  can::CodecStatus status;
  if (torque_frame) {
    can::DriveTorqueCommand m;
    status = can::decode(frame, m, session_identity_);
    if (status == can::CodecStatus::kOk &&
        std::fabs(m.target_torque_Nm) > max_torque_cNm_ * can::scale::kTorque_Nm + 1e-9) {
      status = can::CodecStatus::kOutOfRange;  // beyond this axis's configured limit: not clipped,
                                               // refused
    }
    controlword = m.controlword;
    target = m.target_torque_Nm;
    counter = m.sync_counter;
  } else {
    can::DrivePositionCommand m;
    status = can::decode(frame, m, session_identity_);
    controlword = m.controlword;
    target = m.target_position_rad;
    counter = m.sync_counter;
  }
  if (session_identity_ == 0 && status == can::CodecStatus::kOk)
    status = can::CodecStatus::kBadCrc;  // no identity learned
  if (status == can::CodecStatus::kBadCrc) {
    refuse_unauthenticated(now_s);
    return true;
  }
  if (status != can::CodecStatus::kOk) {
    counters_.rejects.count(status);
    return true;
  }
  if (have_command_ && counter == last_command_counter_ && frame != accepted_frame_) {
    // A second, different command for this SYNC: another sender on the master's identifier.
    // No command of this period can be trusted: fault (torque off, brake).
    ++counters_.rejects.conflicting;
    fault(can::cia301::emcy::kProtocolError, kSecondSenderDetail);
    return true;
  }
  if (counter != last_sync_ || have_command_) {  // answers an older SYNC, or a repeat this period
    ++counters_.rejects.stale;
    return true;
  }
  accepted_frame_ = frame;
  if (commanded_once_ && counter != can::cia301::next_sync_counter(last_command_counter_)) {
    const int distance = (counter - last_command_counter_ + can::cia301::kSyncCounterOverflow) %
                         can::cia301::kSyncCounterOverflow;
    counters_.rejects.sequence_gaps += static_cast<std::uint32_t>(distance > 0 ? distance - 1 : 0);
  }
  accept_command(controlword, target, counter);
  last_command_s_ = now_s;
  return true;
}

void DriveNode::accept_command(std::uint16_t controlword, double target, std::uint8_t counter) {
  have_command_ = true;
  commanded_once_ = true;
  last_command_counter_ = counter;
  command_controlword_ = controlword;
  command_target_ = target;
}

void DriveNode::fault(std::uint16_t emcy_code, std::uint8_t detail) {
  if (machine_.state() == DriveState::kFault ||
      machine_.state() == DriveState::kFaultReactionActive)
    return;
  machine_.raise_fault();
  faulted_ = true;
  send_emcy(emcy_code, detail);
  actuate();  // the command torque goes at once, not at the next SYNC
}

void DriveNode::on_clock(double now_s) {
  if (machine_.follows_command()) {
    if (now_s - last_sync_s_ > parameters_.sync_timeout_s) {
      fault(can::cia301::emcy::kSyncTimeout, 0);
    } else if (commanded_once_ && now_s - last_command_s_ > parameters_.command_timeout_s) {
      fault(can::cia301::emcy::kCommandTimeout, 0);
    }
  }
  // Without SYNC, quick stop and fault reaction still progress, one step per period.
  if (machine_.braking() && now_s - last_step_s_ >= parameters_.period_s - 1e-9) {
    last_step_s_ = now_s;
    step_state_machine();
  }
}

void DriveNode::step_state_machine() {
  // Quick stop / fault reaction: braked by the motor until at rest, the holding brake engaging
  // after at most kMaxBrakingCycles (a damping torque alone never stops a joint that gravity
  // pulls: the arm would sink for ever).
  braking_cycles_ = machine_.braking() ? braking_cycles_ + 1 : 0;
  machine_.step(std::fabs(plant_.read(joint_).velocity_rad_s) < parameters_.at_rest_rad_s ||
                braking_cycles_ > kMaxBrakingCycles);
  actuate();
}

void DriveNode::on_leave_operational(double /*now_s*/) {
  if (machine_.follows_command() || machine_.braking())
    fault(can::cia301::emcy::kProtocolError, kLeftOperationalDetail);
}

bool DriveNode::sync_in_sequence(std::uint8_t counter) {
  if (last_sync_ == 0) return true;
  if (counter ==
      last_sync_) {  // a duplicate (or a second producer repeating it): not acted on twice
    ++counters_.rejects.stale;
    return false;
  }
  const int ahead = (counter - last_sync_ + can::cia301::kSyncCounterOverflow) %
                    can::cia301::kSyncCounterOverflow;
  if (ahead >= can::cia301::kSyncCounterOverflow -
                   kSyncBacklog) {  // behind the last: a second SYNC producer
    ++counters_.rejects.conflicting;
    fault(can::cia301::emcy::kProtocolError, kSyncOutOfSequenceDetail);
    return false;
  }
  return true;
}

void DriveNode::on_master_heartbeat_lost(double /*now_s*/) {
  if (machine_.follows_command()) fault(can::cia301::emcy::kHeartbeatError, 0);
}

void DriveNode::actuate() {
  const JointMeasurement now = plant_.read(joint_);
  const double max_torque = max_torque_cNm_ * can::scale::kTorque_Nm;
  double torque = 0.0;
  if (machine_.follows_command()) {
    if (mode_ == ModeOfOperation::kCyclicSynchronousTorque) {
      torque = command_target_;
    } else {
      torque = parameters_.position_kp_Nm_rad * (command_target_ - now.position_rad) -
               parameters_.position_kd_Nm_s_rad * now.velocity_rad_s;
    }
  } else if (machine_.braking()) {
    torque = -parameters_.brake_kd_Nm_s_rad * now.velocity_rad_s;
  }
  const bool limited = std::fabs(torque) > max_torque;
  torque = std::clamp(torque, -max_torque, max_torque);
  machine_.set_internal_limit_active(limited);
  // Fault reaction: the holding brake engages at once (safe brake control with the torque
  // off); braking with the motor alone lets gravity pull the arm down for up to
  // kMaxBrakingCycles (measured in tests/fault/test_fault_campaign.cpp: 14..31 mm of tip motion
  // after a drive fault). Quick stop (the master's request) brakes with the motor.
  const bool brake =
      machine_.brake_applied() || machine_.state() == DriveState::kFaultReactionActive;
  if (brake) torque = 0.0;
  applied_torque_Nm_ = torque;
  brake_engaged_ = brake;
  plant_.set_brake(joint_, brake);
  plant_.apply_torque(joint_, torque);
}

void DriveNode::on_sync(std::uint8_t counter, double now_s) {
  if (!sync_in_sequence(counter)) return;
  last_sync_s_ = now_s;
  const bool expecting =
      pdo_active(pdos_[mode_ == ModeOfOperation::kCyclicSynchronousPosition ? 1 : 0]);
  if (have_command_) {
    missed_in_row_ = 0;
    const DriveState before = machine_.state();
    machine_.apply_controlword(command_controlword_);
    if (before == DriveState::kFault && machine_.state() != DriveState::kFault) {
      faulted_ = false;
      send_emcy(can::cia301::emcy::kNoError, 0);  // error reset
    }
  } else if (expecting && commanded_once_) {
    ++counters_.missed_commands;
    if (++missed_in_row_ > kMaxMissedCommands && machine_.follows_command()) {
      fault(can::cia301::emcy::kCommandTimeout, static_cast<std::uint8_t>(missed_in_row_));
    }
  }
  last_step_s_ = now_s;
  step_state_machine();

  // Feedback sampled at this SYNC.
  const JointMeasurement m = plant_.read(joint_);
  can::CanFrame f;
  if (pdo_active(pdos_[2])) {
    if (can::encode(can::DriveMotionFeedback{node(), m.position_rad, m.velocity_rad_s, counter},
                    f) == can::CodecStatus::kOk) {
      send(f);
    } else {
      fault(can::cia301::emcy::kPositionLimit, 0);  // beyond what the protocol can report
    }
  }
  if (pdo_active(pdos_[3]) &&
      can::encode(
          can::DriveStatusFeedback{node(), machine_.statusword(), m.torque_Nm,
                                   static_cast<std::int8_t>(mode_), error_register(), counter},
          f) == can::CodecStatus::kOk) {
    send(f);
  }
  last_sync_ = counter;
  have_command_ = false;
}

}  // namespace needle::sim
