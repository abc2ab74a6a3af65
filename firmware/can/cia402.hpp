#pragma once
// CiA 402 (drives and motion control) constants and the master-side view of the drive state
// machine: statusword decoding and the controlword that moves a drive toward a wanted state.
#include <cstdint>

namespace needle::can::cia402 {

// Device type (0x1000) of a CiA 402 servo drive: profile 402 (0x0192), type servo (0x0002).
inline constexpr std::uint32_t kDeviceTypeServoDrive = 0x00020192;

namespace od {
inline constexpr std::uint16_t kControlword = 0x6040;
inline constexpr std::uint16_t kStatusword = 0x6041;
inline constexpr std::uint16_t kModesOfOperation = 0x6060;
inline constexpr std::uint16_t kModesOfOperationDisplay = 0x6061;
inline constexpr std::uint16_t kPositionActualValue = 0x6064;
inline constexpr std::uint16_t kVelocityActualValue = 0x606C;
inline constexpr std::uint16_t kTargetTorque =
    0x6071;  // per mille of rated torque (not used on the bus)
inline constexpr std::uint16_t kMaxTorque = 0x6072;  // per mille of rated torque
inline constexpr std::uint16_t kTorqueActualValue = 0x6077;
inline constexpr std::uint16_t kTargetPosition = 0x607A;
inline constexpr std::uint16_t kMotorRatedTorque = 0x6076;  // mNm
// Manufacturer-specific objects of the needle drives (finer units than the profile's, see
// hal/dbc/PROTOCOL.md "Scaling"): all INTEGER, fixed units.
inline constexpr std::uint16_t kTargetTorqueMilliNm = 0x2071;         // INTEGER24, 0.001 Nm
inline constexpr std::uint16_t kTorqueActualCentiNm = 0x2077;         // INTEGER16, 0.01 Nm
inline constexpr std::uint16_t kTargetPositionMicroRad = 0x207A;      // INTEGER32, 1e-6 rad
inline constexpr std::uint16_t kPositionActualMicroRad = 0x2064;      // INTEGER32, 1e-6 rad
inline constexpr std::uint16_t kVelocityActualMilliRadPerS = 0x206C;  // INTEGER16, 1e-3 rad/s
inline constexpr std::uint16_t kE2eCounter = 0x2F00;        // UNSIGNED8, SYNC counter echo
inline constexpr std::uint16_t kE2eCrc = 0x2F01;            // UNSIGNED8, CRC-8H2F
inline constexpr std::uint16_t kMaxTorqueCentiNm = 0x2072;  // UNSIGNED16, 0.01 Nm
// UNSIGNED32, write-only, pre-operational only: the master's session identity that keys the
// commands' CRC (hal/dbc/PROTOCOL.md, "Master identity"); never 0.
inline constexpr std::uint16_t kMasterSessionIdentity = 0x2010;
}  // namespace od

enum class ModeOfOperation : std::int8_t {
  kNone = 0,
  kCyclicSynchronousPosition = 8,
  kCyclicSynchronousTorque = 10,
};

// Statusword bits.
namespace sw {
inline constexpr std::uint16_t kReadyToSwitchOn = 1u << 0;
inline constexpr std::uint16_t kSwitchedOn = 1u << 1;
inline constexpr std::uint16_t kOperationEnabled = 1u << 2;
inline constexpr std::uint16_t kFault = 1u << 3;
inline constexpr std::uint16_t kVoltageEnabled = 1u << 4;
inline constexpr std::uint16_t kQuickStop = 1u << 5;  // 0 = quick stop active
inline constexpr std::uint16_t kSwitchOnDisabled = 1u << 6;
inline constexpr std::uint16_t kWarning = 1u << 7;
inline constexpr std::uint16_t kRemote = 1u << 9;
inline constexpr std::uint16_t kTargetReached = 1u << 10;
inline constexpr std::uint16_t kInternalLimitActive = 1u << 11;
inline constexpr std::uint16_t kDriveFollowsCommand = 1u << 12;  // CST/CSP: target value used
inline constexpr std::uint16_t kFollowingError = 1u << 13;       // CSP
}  // namespace sw

// Controlword bits and the device-control commands (CiA 402 table "device control commands").
namespace cw {
inline constexpr std::uint16_t kSwitchOn = 1u << 0;
inline constexpr std::uint16_t kEnableVoltage = 1u << 1;
inline constexpr std::uint16_t kQuickStop = 1u << 2;  // 0 = quick stop requested
inline constexpr std::uint16_t kEnableOperation = 1u << 3;
inline constexpr std::uint16_t kFaultReset = 1u << 7;
inline constexpr std::uint16_t kHalt = 1u << 8;

inline constexpr std::uint16_t kCmdShutdown = 0x0006;
inline constexpr std::uint16_t kCmdSwitchOn = 0x0007;
inline constexpr std::uint16_t kCmdEnableOperation = 0x000F;
inline constexpr std::uint16_t kCmdDisableVoltage = 0x0000;
inline constexpr std::uint16_t kCmdQuickStop = 0x0002;
inline constexpr std::uint16_t kCmdDisableOperation = 0x0007;
inline constexpr std::uint16_t kCmdFaultReset = 0x0080;
}  // namespace cw

enum class DriveState : std::uint8_t {
  kNotReadyToSwitchOn,
  kSwitchOnDisabled,
  kReadyToSwitchOn,
  kSwitchedOn,
  kOperationEnabled,
  kQuickStopActive,
  kFaultReactionActive,
  kFault,
  kUnknown,  // statusword pattern that CiA 402 does not define
};

const char* to_string(DriveState state);

// State coded in a statusword (bits 0-3, 5, 6; CiA 402 table "state coding").
DriveState decode_statusword(std::uint16_t statusword);

// Statusword bits 0-3, 5, 6 that code `state` (the drive side's encoder of the same table).
std::uint16_t statusword_bits(DriveState state);

// Device-control command decoded from a controlword (drive side).
enum class DeviceCommand : std::uint8_t {
  kShutdown,
  kSwitchOn,
  kEnableOperation,  // "switch on + enable operation" from Switched on / Ready, or enable from QS
  kDisableVoltage,
  kQuickStop,
  kDisableOperation,
  kFaultReset,  // rising edge of bit 7 is detected by the state machine, not here
  kNone,        // reserved bit pattern
};
DeviceCommand decode_controlword(std::uint16_t controlword);

// Master side: the controlword that takes a drive in `current` one transition closer to
// `target` (kOperationEnabled, kSwitchOnDisabled or kQuickStopActive). A fault needs a rising
// edge of the fault-reset bit: pass `fault_reset_phase` alternating false/true on successive
// cycles while the drive is in kFault.
std::uint16_t controlword_toward(DriveState current, DriveState target, bool fault_reset_phase);

}  // namespace needle::can::cia402
