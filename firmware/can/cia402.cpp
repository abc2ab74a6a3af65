#include "firmware/can/cia402.hpp"

namespace needle::can::cia402 {

const char* to_string(DriveState state) {
  switch (state) {
    case DriveState::kNotReadyToSwitchOn:
      return "not ready to switch on";
    case DriveState::kSwitchOnDisabled:
      return "switch on disabled";
    case DriveState::kReadyToSwitchOn:
      return "ready to switch on";
    case DriveState::kSwitchedOn:
      return "switched on";
    case DriveState::kOperationEnabled:
      return "operation enabled";
    case DriveState::kQuickStopActive:
      return "quick stop active";
    case DriveState::kFaultReactionActive:
      return "fault reaction active";
    case DriveState::kFault:
      return "fault";
    case DriveState::kUnknown:
      break;
  }
  return "unknown";
}

DriveState decode_statusword(std::uint16_t statusword) {
  // Patterns of CiA 402: mask 0x4F for the states without the quick-stop bit, 0x6F otherwise.
  const std::uint16_t s4f = statusword & 0x004F;
  const std::uint16_t s6f = statusword & 0x006F;
  if (s4f == 0x0000) return DriveState::kNotReadyToSwitchOn;
  if (s4f == 0x0040) return DriveState::kSwitchOnDisabled;
  if (s6f == 0x0021) return DriveState::kReadyToSwitchOn;
  if (s6f == 0x0023) return DriveState::kSwitchedOn;
  if (s6f == 0x0027) return DriveState::kOperationEnabled;
  if (s6f == 0x0007) return DriveState::kQuickStopActive;
  if (s4f == 0x000F) return DriveState::kFaultReactionActive;
  if (s4f == 0x0008) return DriveState::kFault;
  return DriveState::kUnknown;
}

std::uint16_t statusword_bits(DriveState state) {
  switch (state) {
    case DriveState::kNotReadyToSwitchOn:
      return 0x0000;
    case DriveState::kSwitchOnDisabled:
      return 0x0040;
    case DriveState::kReadyToSwitchOn:
      return 0x0021;
    case DriveState::kSwitchedOn:
      return 0x0023;
    case DriveState::kOperationEnabled:
      return 0x0027;
    case DriveState::kQuickStopActive:
      return 0x0007;
    case DriveState::kFaultReactionActive:
      return 0x000F;
    case DriveState::kFault:
      return 0x0008;
    case DriveState::kUnknown:
      break;
  }
  return 0x0048;  // fault + switch-on-disabled: undefined by CiA 402
}

DeviceCommand decode_controlword(std::uint16_t controlword) {
  // Bits 7, 3, 2, 1, 0 (CiA 402 table "command coding"); 'x' bits masked out.
  if ((controlword & 0x0082) == 0x0000) return DeviceCommand::kDisableVoltage;  // 0xx0x
  if ((controlword & 0x0086) == 0x0002) return DeviceCommand::kQuickStop;       // 0x01x
  if ((controlword & 0x0087) == 0x0006) return DeviceCommand::kShutdown;        // 0x110
  if ((controlword & 0x008F) == 0x0007)
    return DeviceCommand::kSwitchOn;  // 00111 (= disable operation)
  if ((controlword & 0x008F) == 0x000F) return DeviceCommand::kEnableOperation;  // 01111
  if ((controlword & 0x0080) == 0x0080) return DeviceCommand::kFaultReset;       // 1xxxx
  return DeviceCommand::kNone;
}

std::uint16_t controlword_toward(DriveState current, DriveState target, bool fault_reset_phase) {
  if (current == DriveState::kFault) {
    return fault_reset_phase ? cw::kCmdFaultReset : cw::kCmdDisableVoltage;
  }
  if (target == DriveState::kSwitchOnDisabled) return cw::kCmdDisableVoltage;
  if (target == DriveState::kQuickStopActive) {
    return current == DriveState::kOperationEnabled || current == DriveState::kQuickStopActive
               ? cw::kCmdQuickStop
               : cw::kCmdDisableVoltage;
  }
  // Toward operation enabled: 2 (shutdown), 3 (switch on), 4 (enable operation).
  switch (current) {
    case DriveState::kSwitchOnDisabled:
      return cw::kCmdShutdown;
    case DriveState::kReadyToSwitchOn:
      return cw::kCmdSwitchOn;
    case DriveState::kSwitchedOn:
    case DriveState::kOperationEnabled:
      return cw::kCmdEnableOperation;
    case DriveState::kQuickStopActive:
      return cw::kCmdDisableVoltage;  // 12, then up again
    default:
      return cw::kCmdDisableVoltage;
  }
}

}  // namespace needle::can::cia402
