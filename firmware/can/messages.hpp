#pragma once
// The messages of the needle bus in physical units. firmware/can/codec.hpp turns each into
// exactly one CanFrame and back.
#include <array>
#include <cstdint>

#include "firmware/can/cia301.hpp"

namespace needle::can {

struct NmtMessage {
  cia301::NmtCommand command = cia301::NmtCommand::kStart;
  std::uint8_t node = 0;  // 0 = all nodes
};

struct SyncMessage {
  std::uint8_t counter = 1;  // 1..240
};

struct HeartbeatMessage {
  std::uint8_t node = 0;
  cia301::NmtState state = cia301::NmtState::kBootUp;
};

struct EmergencyMessage {
  std::uint8_t node = 0;
  std::uint16_t error_code = 0;
  std::uint8_t error_register = 0;
  std::array<std::uint8_t, 5> manufacturer{};
};

// Expedited SDO (<= 4 data bytes), the only kind the needle nodes use.
struct SdoRequest {
  enum class Kind : std::uint8_t { kDownload, kUpload };
  std::uint8_t node = 0;
  Kind kind = Kind::kUpload;
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint8_t size = 0;  // download: 1..4 bytes
  std::uint32_t value = 0;
};

struct SdoResponse {
  enum class Kind : std::uint8_t { kDownloadAck, kUploadData, kAbort };
  std::uint8_t node = 0;
  Kind kind = Kind::kDownloadAck;
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint8_t size = 0;    // upload: 1..4 bytes
  std::uint32_t value = 0;  // upload data or abort code
};

// RPDO1 (0x200+n), cyclic synchronous torque.
struct DriveTorqueCommand {
  std::uint8_t node = 0;
  std::uint16_t controlword = 0;
  double target_torque_Nm = 0.0;
  std::uint8_t sync_counter = 1;  // counter of the SYNC whose feedback this command answers
};

// RPDO2 (0x300+n), cyclic synchronous position.
struct DrivePositionCommand {
  std::uint8_t node = 0;
  std::uint16_t controlword = 0;
  double target_position_rad = 0.0;
  std::uint8_t sync_counter = 1;
};

// TPDO1 (0x180+n).
struct DriveMotionFeedback {
  std::uint8_t node = 0;
  double position_rad = 0.0;
  double velocity_rad_s = 0.0;
  std::uint8_t sync_counter = 1;  // the SYNC at which the values were sampled
};

// TPDO2 (0x280+n).
struct DriveStatusFeedback {
  std::uint8_t node = 0;
  std::uint16_t statusword = 0;
  double torque_Nm = 0.0;
  std::int8_t mode_display = 0;
  std::uint8_t error_register = 0;
  std::uint8_t sync_counter = 1;
};

// Tracker pose sample, sent as four frames that share `sequence` (firmware/can/codec.hpp).
namespace tracker_flags {
inline constexpr std::uint8_t kPoseValid = 1u << 0;       // the tracker computed a pose
inline constexpr std::uint8_t kPartlyOccluded = 1u << 1;  // some markers hidden (pose still valid)
inline constexpr std::uint8_t kDefined = kPoseValid | kPartlyOccluded;
}  // namespace tracker_flags

struct TrackerHeader {
  std::uint32_t timestamp_us = 0;  // tracker clock at exposure
  std::uint8_t flags = 0;
  double fit_rms_m = 0.0;  // marker fit residual
  std::uint8_t sequence = 0;
};
struct TrackerPositionXy {
  double x_m = 0.0, y_m = 0.0;
  std::uint8_t sequence = 0;
};
struct TrackerPositionZQw {
  double z_m = 0.0, qw = 1.0;
  std::uint8_t sequence = 0;
};
struct TrackerQuaternionXyz {
  double qx = 0.0, qy = 0.0, qz = 0.0;
  std::uint8_t sequence = 0;
};

}  // namespace needle::can
