#pragma once
// Who is on the needle bus, at which COB-IDs, and the units of every value on it.
// The scaling of each value is justified in hal/dbc/PROTOCOL.md ("Scaling"); the DBC file
// hal/dbc/needle_bus.dbc describes the same frames and is tested against this module.
#include <cstdint>

#include "firmware/can/cia301.hpp"
#include "firmware/common/dimensions.hpp"

namespace needle::can {

inline constexpr std::uint8_t kFirstDriveNode = 1;  // drives A1..A7 are nodes 1..7
inline constexpr std::uint8_t kLastDriveNode = kFirstDriveNode + kJoints - 1;
inline constexpr std::uint8_t kTrackerNode = 0x10;  // optical tracker gateway
inline constexpr std::uint8_t kMasterNode = 0x7F;   // controller (NMT master, SYNC producer)

inline constexpr bool is_drive_node(std::uint8_t node) {
  return node >= kFirstDriveNode && node <= kLastDriveNode;
}
inline constexpr int joint_of_node(std::uint8_t node) { return node - kFirstDriveNode; }
inline constexpr std::uint8_t node_of_joint(int joint) {
  return static_cast<std::uint8_t>(kFirstDriveNode + joint);
}

// COB-IDs of the process data.
inline constexpr std::uint32_t drive_torque_command_id(std::uint8_t node) { return cia301::kRpdo1Base + node; }
inline constexpr std::uint32_t drive_position_command_id(std::uint8_t node) { return cia301::kRpdo2Base + node; }
inline constexpr std::uint32_t drive_motion_feedback_id(std::uint8_t node) { return cia301::kTpdo1Base + node; }
inline constexpr std::uint32_t drive_status_feedback_id(std::uint8_t node) { return cia301::kTpdo2Base + node; }
inline constexpr std::uint32_t kTrackerHeaderId = cia301::kTpdo1Base + kTrackerNode;
inline constexpr std::uint32_t kTrackerPositionXyId = cia301::kTpdo2Base + kTrackerNode;
inline constexpr std::uint32_t kTrackerPositionZQwId = cia301::kTpdo3Base + kTrackerNode;
inline constexpr std::uint32_t kTrackerQuaternionXyzId = cia301::kTpdo4Base + kTrackerNode;

// Frame lengths (DLC). Every process-data frame ends with counter + CRC (firmware/can/e2e.hpp).
inline constexpr std::uint8_t kSyncLength = 1;
inline constexpr std::uint8_t kNmtLength = 2;
inline constexpr std::uint8_t kHeartbeatLength = 1;
inline constexpr std::uint8_t kEmergencyLength = 8;
inline constexpr std::uint8_t kSdoLength = 8;
inline constexpr std::uint8_t kDriveTorqueCommandLength = 7;
inline constexpr std::uint8_t kDrivePositionCommandLength = 8;
inline constexpr std::uint8_t kDriveMotionFeedbackLength = 8;
inline constexpr std::uint8_t kDriveStatusFeedbackLength = 8;
inline constexpr std::uint8_t kTrackerFrameLength = 8;

// Units (one least significant bit) and the ranges a decoder accepts.
namespace scale {
inline constexpr double kPosition_rad = 1e-6;         // INTEGER32
inline constexpr double kVelocity_rad_s = 1e-3;       // INTEGER16
inline constexpr double kTargetTorque_Nm = 0.001;     // INTEGER24 (command: see PROTOCOL.md budget)
inline constexpr double kTorque_Nm = 0.01;            // INTEGER16 (measured torque)
inline constexpr double kTrackerPosition_m = 1e-6;    // INTEGER24
inline constexpr double kQuaternion = 1.0 / 32768.0;  // INTEGER16, +1 saturates to 32767
inline constexpr double kTrackerFitRms_m = 10e-6;     // UNSIGNED8
inline constexpr double kTrackerTime_s = 1e-6;        // UNSIGNED32, wraps after 71.6 min
}  // namespace scale

namespace limit {
inline constexpr double kPosition_rad = 3.1416;     // every LBR axis is inside +-175 deg
inline constexpr double kVelocity_rad_s = 10.0;     // 3x the fastest axis (180 deg/s)
inline constexpr double kTorque_Nm = 250.0;         // above the 176 Nm peak of A1/A2
inline constexpr double kTrackerPosition_m = 4.0;   // tracker working volume
inline constexpr double kQuaternionNormTolerance = 1e-3;  // quantisation error is <= 4e-5
inline constexpr double kTrackerFitRms_m = 2.55e-3;
}  // namespace limit

}  // namespace needle::can
