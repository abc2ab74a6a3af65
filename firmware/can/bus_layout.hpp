#pragma once
// Who is on the needle bus, at which COB-IDs, and the units of every value on it. Node numbers,
// lengths, `scale` and `limit` come from the one frame table, codegen/can/frame_table.json, via
// the generated header; the DBC hal/dbc/needle_bus.dbc is generated from the same table. The
// scaling of each value is justified in hal/dbc/PROTOCOL.md ("Scaling").
#include <cstdint>

#include "firmware/can/cia301.hpp"
#include "firmware/can/generated/needle_bus_layout.hpp"
#include "firmware/common/dimensions.hpp"

namespace needle::can {

static_assert(kDriveNodeCount == kJoints, "frame_table.json: one drive node per joint");
inline constexpr std::uint8_t kLastDriveNode = kFirstDriveNode + kJoints - 1;

inline constexpr bool is_drive_node(std::uint8_t node) {
  return node >= kFirstDriveNode && node <= kLastDriveNode;
}
inline constexpr int joint_of_node(std::uint8_t node) { return node - kFirstDriveNode; }
inline constexpr std::uint8_t node_of_joint(int joint) {
  return static_cast<std::uint8_t>(kFirstDriveNode + joint);
}

// COB-IDs of the process data.
inline constexpr std::uint32_t drive_torque_command_id(std::uint8_t node) {
  return cia301::kRpdo1Base + node;
}
inline constexpr std::uint32_t drive_position_command_id(std::uint8_t node) {
  return cia301::kRpdo2Base + node;
}
inline constexpr std::uint32_t drive_motion_feedback_id(std::uint8_t node) {
  return cia301::kTpdo1Base + node;
}
inline constexpr std::uint32_t drive_status_feedback_id(std::uint8_t node) {
  return cia301::kTpdo2Base + node;
}
inline constexpr std::uint32_t kTrackerHeaderId = cia301::kTpdo1Base + kTrackerNode;
inline constexpr std::uint32_t kTrackerPositionXyId = cia301::kTpdo2Base + kTrackerNode;
inline constexpr std::uint32_t kTrackerPositionZQwId = cia301::kTpdo3Base + kTrackerNode;
inline constexpr std::uint32_t kTrackerQuaternionXyzId = cia301::kTpdo4Base + kTrackerNode;

// COB-IDs of the generated layouts agree with CiA 301's predefined connection set.
static_assert(layout::kNmt.function_code == cia301::kNmtCobId);
static_assert(layout::kSync.function_code == cia301::kSyncCobId);
static_assert(layout::kEmergency.function_code == cia301::kEmcyBase);
static_assert(layout::kSdoResponse.function_code == cia301::kSdoTxBase);
static_assert(layout::kSdoRequest.function_code == cia301::kSdoRxBase);
static_assert(layout::kHeartbeat.function_code == cia301::kHeartbeatBase);
static_assert(layout::kDriveTorqueCommand.function_code == cia301::kRpdo1Base);
static_assert(layout::kDrivePositionCommand.function_code == cia301::kRpdo2Base);
static_assert(layout::kDriveMotionFeedback.function_code == cia301::kTpdo1Base);
static_assert(layout::kDriveStatusFeedback.function_code == cia301::kTpdo2Base);
static_assert(layout::kTrackerHeader.function_code + kTrackerNode == kTrackerHeaderId);
static_assert(layout::kTrackerPositionXy.function_code + kTrackerNode == kTrackerPositionXyId);
static_assert(layout::kTrackerPositionZQw.function_code + kTrackerNode == kTrackerPositionZQwId);
static_assert(layout::kTrackerQuaternionXyz.function_code + kTrackerNode ==
              kTrackerQuaternionXyzId);

}  // namespace needle::can
