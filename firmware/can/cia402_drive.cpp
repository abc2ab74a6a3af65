#include "firmware/can/cia402_drive.hpp"

namespace needle::can::cia402 {

void DriveStateMachine::go(DriveState next) {
  if (next != state_) ++transitions_;
  state_ = next;
}

void DriveStateMachine::power_on() {
  state_ = DriveState::kNotReadyToSwitchOn;  // 0
  go(DriveState::kSwitchOnDisabled);         // 1
  last_fault_reset_bit_ = false;
}

bool DriveStateMachine::apply_controlword(std::uint16_t controlword) {
  const bool fault_reset_bit = (controlword & cw::kFaultReset) != 0;
  const bool rising_edge = fault_reset_bit && !last_fault_reset_bit_;
  last_fault_reset_bit_ = fault_reset_bit;
  const DriveState before = state_;
  const DeviceCommand command = decode_controlword(controlword);

  switch (state_) {
    case DriveState::kSwitchOnDisabled:
      if (command == DeviceCommand::kShutdown) go(DriveState::kReadyToSwitchOn);  // 2
      break;
    case DriveState::kReadyToSwitchOn:
      if (command == DeviceCommand::kSwitchOn)
        go(DriveState::kSwitchedOn);  // 3
      else if (command == DeviceCommand::kEnableOperation)
        go(DriveState::kSwitchedOn);  // 3 (then 4 next)
      else if (command == DeviceCommand::kDisableVoltage || command == DeviceCommand::kQuickStop) {
        go(DriveState::kSwitchOnDisabled);  // 7
      }
      break;
    case DriveState::kSwitchedOn:
      if (command == DeviceCommand::kEnableOperation)
        go(DriveState::kOperationEnabled);  // 4
      else if (command == DeviceCommand::kShutdown)
        go(DriveState::kReadyToSwitchOn);  // 6
      else if (command == DeviceCommand::kDisableVoltage || command == DeviceCommand::kQuickStop) {
        go(DriveState::kSwitchOnDisabled);  // 10
      }
      break;
    case DriveState::kOperationEnabled:
      if (command == DeviceCommand::kSwitchOn)
        go(DriveState::kSwitchedOn);  // 5 (disable operation)
      else if (command == DeviceCommand::kShutdown)
        go(DriveState::kReadyToSwitchOn);  // 8
      else if (command == DeviceCommand::kDisableVoltage)
        go(DriveState::kSwitchOnDisabled);  // 9
      else if (command == DeviceCommand::kQuickStop)
        go(DriveState::kQuickStopActive);  // 11
      break;
    case DriveState::kQuickStopActive:
      if (command == DeviceCommand::kDisableVoltage) go(DriveState::kSwitchOnDisabled);  // 12
      break;  // option code 2: no transition 16 back to Operation enabled
    case DriveState::kFault:
      if (rising_edge) go(DriveState::kSwitchOnDisabled);  // 15
      break;
    case DriveState::kNotReadyToSwitchOn:
    case DriveState::kFaultReactionActive:
    case DriveState::kUnknown:
      break;  // no controlword acts here
  }
  return state_ != before;
}

void DriveStateMachine::raise_fault() {
  if (state_ == DriveState::kFault || state_ == DriveState::kFaultReactionActive) return;
  go(DriveState::kFaultReactionActive);  // 13
}

void DriveStateMachine::step(bool axis_at_rest) {
  if (!axis_at_rest) return;
  if (state_ == DriveState::kFaultReactionActive)
    go(DriveState::kFault);  // 14
  else if (state_ == DriveState::kQuickStopActive)
    go(DriveState::kSwitchOnDisabled);  // 12 (automatic)
}

std::uint16_t DriveStateMachine::statusword() const {
  std::uint16_t word = statusword_bits(state_);
  const bool voltage = state_ != DriveState::kNotReadyToSwitchOn &&
                       state_ != DriveState::kSwitchOnDisabled && state_ != DriveState::kFault;
  if (voltage) word |= sw::kVoltageEnabled;
  // Bit 5 (quick stop) is 1 when no quick stop is active; it is part of the state code in
  // RTSO/SO/OE/QSA and free in the others, where the drive reports "not active".
  if (state_ == DriveState::kSwitchOnDisabled || state_ == DriveState::kNotReadyToSwitchOn ||
      state_ == DriveState::kFault) {
    word |= sw::kQuickStop;
  }
  if (state_ == DriveState::kFaultReactionActive)
    word &= static_cast<std::uint16_t>(~sw::kQuickStop);
  word |= sw::kRemote;
  if (follows_command()) word |= sw::kDriveFollowsCommand;
  if (warning_) word |= sw::kWarning;
  if (internal_limit_) word |= sw::kInternalLimitActive;
  return word;
}

}  // namespace needle::can::cia402
