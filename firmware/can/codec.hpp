#pragma once
// Encoding and decoding of every frame on the needle bus: the one fixed-size module shared by
// the firmware, the HAL's CANopen master and the simulator's nodes. No heap, no exceptions.
//
// encode(): validates the message (finite, in range, known command) and writes one frame; on
// error the frame is left untouched and must not be sent. decode(): checks identifier, length,
// E2E CRC, reserved bits and ranges before it writes the message; the message is written only
// when the status is kOk, so a caller can never act on a rejected frame.
#include <cstdint>

#include "firmware/can/can_frame.hpp"
#include "firmware/can/messages.hpp"

namespace needle::can {

enum class CodecStatus : std::uint8_t {
  kOk,
  kUnknownId,  // identifier not on the needle bus
  kWrongKind,  // identifier of another message type than the decoder's
  kWrongLength,
  kBadCrc,
  kOutOfRange,  // value outside the protocol range (bus_layout.hpp `limit`)
  kNotFinite,   // NaN or infinity handed to an encoder
  kReservedBitsSet,
  kUnknownCommand,  // NMT/SDO command byte or NMT state not defined
  kCount
};
const char* to_string(CodecStatus status);

enum class MessageKind : std::uint8_t {
  kNmt,
  kSync,
  kEmergency,
  kSdoRequest,
  kSdoResponse,
  kHeartbeat,
  kDriveTorqueCommand,
  kDrivePositionCommand,
  kDriveMotionFeedback,
  kDriveStatusFeedback,
  kTrackerHeader,
  kTrackerPositionXy,
  kTrackerPositionZQw,
  kTrackerQuaternionXyz,
  kUnknown,
};
const char* to_string(MessageKind kind);

struct FrameAddress {
  MessageKind kind = MessageKind::kUnknown;
  std::uint8_t node = 0;  // 0 for NMT and SYNC
};

// Which message an identifier carries on the needle bus (drives 1..7, tracker 0x10, master 0x7F).
FrameAddress classify(std::uint32_t id);

CodecStatus encode(const NmtMessage& message, CanFrame& frame);
CodecStatus encode(const SyncMessage& message, CanFrame& frame);
CodecStatus encode(const HeartbeatMessage& message, CanFrame& frame);
CodecStatus encode(const EmergencyMessage& message, CanFrame& frame);
CodecStatus encode(const SdoRequest& message, CanFrame& frame);
CodecStatus encode(const SdoResponse& message, CanFrame& frame);
// The commands' CRC is keyed by the master's session identity (firmware/can/e2e.hpp; 0: none,
// the plain CRC, which a drive that learned an identity refuses).
CodecStatus encode(const DriveTorqueCommand& message, CanFrame& frame,
                   std::uint32_t session_identity = 0);
CodecStatus encode(const DrivePositionCommand& message, CanFrame& frame,
                   std::uint32_t session_identity = 0);
CodecStatus encode(const DriveMotionFeedback& message, CanFrame& frame);
CodecStatus encode(const DriveStatusFeedback& message, CanFrame& frame);
CodecStatus encode(const TrackerHeader& message, CanFrame& frame);
CodecStatus encode(const TrackerPositionXy& message, CanFrame& frame);
CodecStatus encode(const TrackerPositionZQw& message, CanFrame& frame);
CodecStatus encode(const TrackerQuaternionXyz& message, CanFrame& frame);

CodecStatus decode(const CanFrame& frame, NmtMessage& message);
CodecStatus decode(const CanFrame& frame, SyncMessage& message);
CodecStatus decode(const CanFrame& frame, HeartbeatMessage& message);
CodecStatus decode(const CanFrame& frame, EmergencyMessage& message);
CodecStatus decode(const CanFrame& frame, SdoRequest& message);
CodecStatus decode(const CanFrame& frame, SdoResponse& message);
CodecStatus decode(const CanFrame& frame, DriveTorqueCommand& message,
                   std::uint32_t session_identity = 0);
CodecStatus decode(const CanFrame& frame, DrivePositionCommand& message,
                   std::uint32_t session_identity = 0);
CodecStatus decode(const CanFrame& frame, DriveMotionFeedback& message);
CodecStatus decode(const CanFrame& frame, DriveStatusFeedback& message);
CodecStatus decode(const CanFrame& frame, TrackerHeader& message);
CodecStatus decode(const CanFrame& frame, TrackerPositionXy& message);
CodecStatus decode(const CanFrame& frame, TrackerPositionZQw& message);
CodecStatus decode(const CanFrame& frame, TrackerQuaternionXyz& message);

// Counts of rejected frames by reason, for the HAL's and the nodes' health reports.
struct RejectCounters {
  std::uint32_t by_status[static_cast<int>(CodecStatus::kCount)] = {};
  std::uint32_t sequence_gaps = 0;  // frames whose counter skipped values
  std::uint32_t stale = 0;          // counter repeated or not the expected one
  // Same identifier and counter as a frame already taken, other content: a second sender on the
  // identifier (a rogue node, spoofing). An identical repeat is a benign duplicate (stale).
  std::uint32_t conflicting = 0;
  void count(CodecStatus status) {
    if (status != CodecStatus::kOk && status < CodecStatus::kCount)
      ++by_status[static_cast<int>(status)];
  }
  std::uint32_t of(CodecStatus status) const { return by_status[static_cast<int>(status)]; }
  std::uint32_t total() const {
    std::uint32_t sum = sequence_gaps + stale + conflicting;
    for (int i = 1; i < static_cast<int>(CodecStatus::kCount); ++i) sum += by_status[i];
    return sum;
  }
};

}  // namespace needle::can
