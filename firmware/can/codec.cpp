#include "firmware/can/codec.hpp"

#include <iterator>

#include "firmware/can/bus_layout.hpp"
#include "firmware/can/signal_codec.hpp"

namespace needle::can {
namespace {

using signal_codec::check_header;

// The table's counter ranges are CiA 301's.
static_assert(layout::kSync.signals[0].accept_max == cia301::kSyncCounterOverflow);
static_assert(layout::kDriveTorqueCommand.signals[2].accept_max == cia301::kSyncCounterOverflow);
static_assert(layout::kNmt.signals[1].accept_max >= cia301::kMaxNodeId);

bool is_nmt_state(std::uint32_t s) {
  using cia301::NmtState;
  return s == static_cast<std::uint32_t>(NmtState::kBootUp) ||
         s == static_cast<std::uint32_t>(NmtState::kStopped) ||
         s == static_cast<std::uint32_t>(NmtState::kOperational) ||
         s == static_cast<std::uint32_t>(NmtState::kPreOperational);
}

bool is_nmt_command(std::uint32_t c) {
  using cia301::NmtCommand;
  return c == static_cast<std::uint32_t>(NmtCommand::kStart) ||
         c == static_cast<std::uint32_t>(NmtCommand::kStop) ||
         c == static_cast<std::uint32_t>(NmtCommand::kEnterPreOperational) ||
         c == static_cast<std::uint32_t>(NmtCommand::kResetNode) ||
         c == static_cast<std::uint32_t>(NmtCommand::kResetCommunication);
}

bool is_sdo_node(std::uint8_t node) { return is_drive_node(node) || node == kTrackerNode; }

std::uint32_t size_mask(std::uint8_t size) {
  return size >= 4 ? 0xFFFFFFFFu : ((1u << (8u * size)) - 1u);
}

}  // namespace

// Names in enumerator order (codec.hpp).
// clang-format off
constexpr const char* kStatusNames[] = {
    "ok", "unknown identifier", "identifier of another message", "wrong length", "bad E2E CRC",
    "value out of range", "value not finite", "reserved bits set", "unknown command or state"};
constexpr const char* kKindNames[] = {
    "NMT", "SYNC", "EMCY", "SDO request", "SDO response", "heartbeat", "drive torque command",
    "drive position command", "drive motion feedback", "drive status feedback", "tracker header",
    "tracker position xy", "tracker position z, qw", "tracker quaternion xyz"};
// clang-format on
static_assert(std::size(kStatusNames) == static_cast<std::size_t>(CodecStatus::kCount));
static_assert(std::size(kKindNames) == static_cast<std::size_t>(MessageKind::kUnknown));

const char* to_string(CodecStatus status) {
  return status < CodecStatus::kCount ? kStatusNames[static_cast<std::size_t>(status)] : "?";
}

const char* to_string(MessageKind kind) {
  return kind < MessageKind::kUnknown ? kKindNames[static_cast<std::size_t>(kind)] : "unknown";
}

// Which message each function code of the table carries, and for which nodes.
constexpr unsigned kDrives = 1u << 0, kTracker = 1u << 1, kMaster = 1u << 2;  // node sets
struct Route {
  std::uint32_t function;
  MessageKind kind;
  unsigned nodes;  // node set bits
};
constexpr Route kRoutes[] = {
    {layout::kEmergency.function_code, MessageKind::kEmergency, kDrives | kTracker},
    {layout::kDriveMotionFeedback.function_code, MessageKind::kDriveMotionFeedback, kDrives},
    {layout::kTrackerHeader.function_code, MessageKind::kTrackerHeader, kTracker},
    {layout::kDriveStatusFeedback.function_code, MessageKind::kDriveStatusFeedback, kDrives},
    {layout::kTrackerPositionXy.function_code, MessageKind::kTrackerPositionXy, kTracker},
    {layout::kTrackerPositionZQw.function_code, MessageKind::kTrackerPositionZQw, kTracker},
    {layout::kTrackerQuaternionXyz.function_code, MessageKind::kTrackerQuaternionXyz, kTracker},
    {layout::kDriveTorqueCommand.function_code, MessageKind::kDriveTorqueCommand, kDrives},
    {layout::kDrivePositionCommand.function_code, MessageKind::kDrivePositionCommand, kDrives},
    {layout::kSdoResponse.function_code, MessageKind::kSdoResponse, kDrives | kTracker},
    {layout::kSdoRequest.function_code, MessageKind::kSdoRequest, kDrives | kTracker},
    {layout::kHeartbeat.function_code, MessageKind::kHeartbeat, kDrives | kTracker | kMaster},
};

FrameAddress classify(std::uint32_t id) {
  if (id > kMaxStandardId) return {};
  if (id == layout::kNmt.function_code) return {MessageKind::kNmt, 0};
  if (id == layout::kSync.function_code) return {MessageKind::kSync, 0};
  const std::uint32_t function = id & 0x780u;
  const std::uint8_t node = static_cast<std::uint8_t>(id & 0x7Fu);
  const unsigned set = (is_drive_node(node) ? kDrives : 0u) |
                       (node == kTrackerNode ? kTracker : 0u) |
                       (node == kMasterNode ? kMaster : 0u);
  for (const Route& route : kRoutes) {
    if (route.function == function && (route.nodes & set) != 0) return {route.kind, node};
  }
  return {};
}

// ---- NMT, SYNC, heartbeat, EMCY: generated layouts, CiA 301 checks here -----------------------

namespace sc = signal_codec;
using Values1 = std::array<double, 1>;
using Values2 = std::array<double, 2>;
using Values3 = std::array<double, 3>;
using Values4 = std::array<double, 4>;
using Values5 = std::array<double, 5>;
template <typename T>
std::uint32_t u32(T v) {
  return static_cast<std::uint32_t>(v);
}
template <typename T>
std::uint16_t u16(T v) {
  return static_cast<std::uint16_t>(v);
}
template <typename T>
std::uint8_t u8(T v) {
  return static_cast<std::uint8_t>(v);
}

CodecStatus encode(const NmtMessage& m, CanFrame& frame) {
  if (!is_nmt_command(u32(m.command))) return CodecStatus::kUnknownCommand;
  if (m.node > cia301::kMaxNodeId) return CodecStatus::kOutOfRange;
  return sc::pack(layout::kNmt, 0, Values2{double(m.command), double(m.node)}, frame);
}

CodecStatus decode(const CanFrame& frame, NmtMessage& m) {
  return sc::unpack(layout::kNmt, MessageKind::kNmt, frame, [&m](std::uint8_t, const Values2& v) {
    if (!is_nmt_command(u32(v[0]))) return CodecStatus::kUnknownCommand;
    if (v[1] > cia301::kMaxNodeId) return CodecStatus::kOutOfRange;
    m = {static_cast<cia301::NmtCommand>(v[0]), u8(v[1])};
    return CodecStatus::kOk;
  });
}

CodecStatus encode(const SyncMessage& m, CanFrame& frame) {
  return sc::pack(layout::kSync, 0, Values1{double(m.counter)}, frame);
}

CodecStatus decode(const CanFrame& frame, SyncMessage& m) {
  return sc::unpack(layout::kSync, MessageKind::kSync, frame,
                    [&m](std::uint8_t, const Values1& v) { m = {u8(v[0])}; });
}

CodecStatus encode(const HeartbeatMessage& m, CanFrame& frame) {
  if (m.node > cia301::kMaxNodeId ||
      classify(cia301::kHeartbeatBase + m.node).kind != MessageKind::kHeartbeat) {
    return CodecStatus::kUnknownId;
  }
  if (!is_nmt_state(u32(m.state))) return CodecStatus::kUnknownCommand;
  return sc::pack(layout::kHeartbeat, m.node, Values1{double(m.state)}, frame);
}

CodecStatus decode(const CanFrame& frame, HeartbeatMessage& m) {
  return sc::unpack(layout::kHeartbeat, MessageKind::kHeartbeat, frame,
                    [&m](std::uint8_t node, const Values1& v) {
                      if ((u32(v[0]) & 0x80u) != 0)
                        return CodecStatus::kReservedBitsSet;  // toggle bit: node guarding only
                      if (!is_nmt_state(u32(v[0]))) return CodecStatus::kUnknownCommand;
                      m = {node, static_cast<cia301::NmtState>(v[0])};
                      return CodecStatus::kOk;
                    });
}

CodecStatus encode(const EmergencyMessage& m, CanFrame& frame) {
  const std::uint32_t id = cia301::kEmcyBase + m.node;
  if (m.node == 0 || m.node > cia301::kMaxNodeId || classify(id).kind != MessageKind::kEmergency) {
    return CodecStatus::kUnknownId;
  }
  std::uint64_t manufacturer = 0;  // 5 bytes, little endian
  for (int i = 4; i >= 0; --i)
    manufacturer = (manufacturer << 8) | m.manufacturer[static_cast<std::size_t>(i)];
  const Values3 v{double(m.error_code), double(m.error_register), double(manufacturer)};
  return sc::pack(layout::kEmergency, m.node, v, frame);
}

CodecStatus decode(const CanFrame& frame, EmergencyMessage& m) {
  return sc::unpack(layout::kEmergency, MessageKind::kEmergency, frame,
                    [&m](std::uint8_t node, const Values3& v) {
                      const auto manufacturer = static_cast<std::uint64_t>(v[2]);
                      m = {node, u16(v[0]), u8(v[1]), {}};
                      for (std::size_t i = 0; i < 5; ++i)
                        m.manufacturer[i] = u8(manufacturer >> (8 * i));
                    });
}

// ---- SDO (expedited): both directions share the layout command, index, subindex, data ----------

struct SdoFields {
  std::uint32_t command = 0;
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint32_t data = 0;
};

CodecStatus pack_sdo(const FrameLayout<4>& sdo, std::uint8_t node, const SdoFields& f,
                     CanFrame& frame) {
  return sc::pack(sdo, node,
                  Values4{double(f.command), double(f.index), double(f.subindex), double(f.data)},
                  frame);
}

CodecStatus unpack_sdo(const FrameLayout<4>& sdo, MessageKind kind, const CanFrame& frame,
                       std::uint8_t& node, SdoFields& f) {
  return sc::unpack(sdo, kind, frame, [&](std::uint8_t from, const Values4& v) {
    node = from;
    f = {u32(v[0]), u16(v[1]), u8(v[2]), u32(v[3])};
  });
}

// Expedited command byte: `base` (command specifier, e=1, s=1) with n = 4 - size unused bytes.
CodecStatus expedited(std::uint32_t base, std::uint8_t size, std::uint32_t value, SdoFields& f) {
  if (size < 1 || size > 4 || (value & ~size_mask(size)) != 0) return CodecStatus::kOutOfRange;
  f.command = base | (static_cast<std::uint32_t>(4 - size) << 2);
  f.data = value;
  return CodecStatus::kOk;
}

// The size an expedited command byte announces; data beyond it are reserved bits.
CodecStatus expedited_size(const SdoFields& f, std::uint8_t& size) {
  size = static_cast<std::uint8_t>(4 - ((f.command >> 2) & 0x3u));
  return (f.data & ~size_mask(size)) != 0 ? CodecStatus::kReservedBitsSet : CodecStatus::kOk;
}

constexpr std::uint32_t kExpeditedDownload = 0x23u;  // ccs = 1
constexpr std::uint32_t kExpeditedUpload = 0x43u;    // scs = 2
bool is_expedited(std::uint32_t command, std::uint32_t base) { return (command & 0xF3u) == base; }

CodecStatus encode(const SdoRequest& m, CanFrame& frame) {
  SdoFields f{cia301::sdo::kUploadRequest, m.index, m.subindex, 0};
  CodecStatus s = is_sdo_node(m.node) ? CodecStatus::kOk : CodecStatus::kUnknownId;
  if (s == CodecStatus::kOk && m.kind == SdoRequest::Kind::kDownload)
    s = expedited(kExpeditedDownload, m.size, m.value, f);
  return s == CodecStatus::kOk ? pack_sdo(layout::kSdoRequest, m.node, f, frame) : s;
}

// Kind and size of a request's command byte: expedited download or upload, nothing else.
CodecStatus request_kind(const SdoFields& f, SdoRequest& r) {
  if (is_expedited(f.command, kExpeditedDownload)) {
    r.kind = SdoRequest::Kind::kDownload;
    r.value = f.data;
    return expedited_size(f, r.size);
  }
  // Segmented and block transfers are not used on this bus; an upload request carries no data.
  if (f.command != cia301::sdo::kUploadRequest) return CodecStatus::kUnknownCommand;
  return f.data != 0 ? CodecStatus::kReservedBitsSet : CodecStatus::kOk;
}

// Kind and size of a response's command byte.
CodecStatus response_kind(const SdoFields& f, SdoResponse& r) {
  r.value = f.data;  // upload data or abort code
  switch (f.command) {
    case cia301::sdo::kDownloadResponse:
      r.kind = SdoResponse::Kind::kDownloadAck;
      return f.data != 0 ? CodecStatus::kReservedBitsSet
                         : CodecStatus::kOk;  // bytes 4..7 reserved (CiA 301)
    case cia301::sdo::kAbort:
      r.kind = SdoResponse::Kind::kAbort;
      return CodecStatus::kOk;
    default:
      break;
  }
  r.kind = SdoResponse::Kind::kUploadData;
  return is_expedited(f.command, kExpeditedUpload) ? expedited_size(f, r.size)
                                                   : CodecStatus::kUnknownCommand;
}

template <typename Message, typename Interpret>
CodecStatus decode_sdo(const FrameLayout<4>& sdo, MessageKind kind, const CanFrame& frame,
                       Message& m, Interpret interpret) {
  SdoFields f;
  Message r;
  CodecStatus s = unpack_sdo(sdo, kind, frame, r.node, f);
  if (s == CodecStatus::kOk) {
    r.index = f.index;
    r.subindex = f.subindex;
    s = interpret(f, r);
  }
  if (s == CodecStatus::kOk) m = r;
  return s;
}

CodecStatus decode(const CanFrame& frame, SdoRequest& m) {
  return decode_sdo(layout::kSdoRequest, MessageKind::kSdoRequest, frame, m, request_kind);
}

CodecStatus encode(const SdoResponse& m, CanFrame& frame) {
  const bool abort = m.kind == SdoResponse::Kind::kAbort;
  SdoFields f{abort ? cia301::sdo::kAbort : cia301::sdo::kDownloadResponse, m.index, m.subindex,
              abort ? m.value : 0};
  if (!is_sdo_node(m.node)) return CodecStatus::kUnknownId;
  const CodecStatus s = m.kind == SdoResponse::Kind::kUploadData
                            ? expedited(kExpeditedUpload, m.size, m.value, f)
                            : CodecStatus::kOk;
  return s == CodecStatus::kOk ? pack_sdo(layout::kSdoResponse, m.node, f, frame) : s;
}

CodecStatus decode(const CanFrame& frame, SdoResponse& m) {
  return decode_sdo(layout::kSdoResponse, MessageKind::kSdoResponse, frame, m, response_kind);
}

// ---- process data: the generated layouts (codegen/can/frame_table.json) -----------------------

// The two drive commands share one shape: controlword, one setpoint, sync counter; their CRC is
// keyed by the master's session identity.
static_assert(layout::kDriveTorqueCommand.session_keyed &&
              layout::kDrivePositionCommand.session_keyed);
static_assert(!layout::kDriveMotionFeedback.session_keyed &&
              !layout::kDriveStatusFeedback.session_keyed);

template <typename Command>
CodecStatus encode_command(const FrameLayout<4>& command, const Command& m, double setpoint,
                           CanFrame& frame, std::uint32_t identity) {
  return sc::pack(command, m.node,
                  Values4{double(m.controlword), setpoint, double(m.sync_counter), 0.0}, frame,
                  identity);
}

template <typename Command>
CodecStatus decode_command(const FrameLayout<4>& command, MessageKind kind, const CanFrame& frame,
                           Command& m, std::uint32_t identity) {
  return sc::unpack(
      command, kind, frame,
      [&m](std::uint8_t node, const Values4& v) {
        m = {node, u16(v[0]), v[1], u8(v[2])};
      },
      identity);
}

CodecStatus encode(const DriveTorqueCommand& m, CanFrame& frame, std::uint32_t identity) {
  return encode_command(layout::kDriveTorqueCommand, m, m.target_torque_Nm, frame, identity);
}
CodecStatus decode(const CanFrame& frame, DriveTorqueCommand& m, std::uint32_t identity) {
  return decode_command(layout::kDriveTorqueCommand, MessageKind::kDriveTorqueCommand, frame, m,
                        identity);
}
CodecStatus encode(const DrivePositionCommand& m, CanFrame& frame, std::uint32_t identity) {
  return encode_command(layout::kDrivePositionCommand, m, m.target_position_rad, frame, identity);
}
CodecStatus decode(const CanFrame& frame, DrivePositionCommand& m, std::uint32_t identity) {
  return decode_command(layout::kDrivePositionCommand, MessageKind::kDrivePositionCommand, frame, m,
                        identity);
}

CodecStatus encode(const DriveMotionFeedback& m, CanFrame& frame) {
  const Values4 v{m.position_rad, m.velocity_rad_s, double(m.sync_counter), 0.0};
  return sc::pack(layout::kDriveMotionFeedback, m.node, v, frame);
}

CodecStatus decode(const CanFrame& frame, DriveMotionFeedback& m) {
  return sc::unpack(layout::kDriveMotionFeedback, MessageKind::kDriveMotionFeedback, frame,
                    [&m](std::uint8_t node, const Values4& v) {
                      m = {node, v[0], v[1], u8(v[2])};
                    });
}

CodecStatus encode(const DriveStatusFeedback& m, CanFrame& frame) {
  const std::array<double, 6> v{double(m.statusword),   m.torque_Nm,
                                double(m.mode_display), double(m.error_register),
                                double(m.sync_counter), 0.0};
  return sc::pack(layout::kDriveStatusFeedback, m.node, v, frame);
}

CodecStatus decode(const CanFrame& frame, DriveStatusFeedback& m) {
  return sc::unpack(layout::kDriveStatusFeedback, MessageKind::kDriveStatusFeedback, frame,
                    [&m](std::uint8_t node, const std::array<double, 6>& v) {
                      m = {node,     u16(v[0]), v[1], static_cast<std::int8_t>(v[2]),
                           u8(v[3]), u8(v[4])};
                    });
}

// Tracker pose sample: four frames sharing one sequence number, all sent by the tracker node.
CodecStatus encode(const TrackerHeader& m, CanFrame& frame) {
  const std::array<double, 7> v{double(m.timestamp_us),
                                double(m.flags & 1u),
                                double((m.flags >> 1) & 1u),
                                double(m.flags >> 2),
                                m.fit_rms_m,
                                double(m.sequence),
                                0.0};
  return sc::pack(layout::kTrackerHeader, kTrackerNode, v, frame);
}

CodecStatus decode(const CanFrame& frame, TrackerHeader& m) {
  return sc::unpack(
      layout::kTrackerHeader, MessageKind::kTrackerHeader, frame,
      [&m](std::uint8_t, const std::array<double, 7>& v) {
        m = {static_cast<std::uint32_t>(v[0]), u8(u8(v[1]) | (u8(v[2]) << 1)), v[4], u8(v[5])};
      });
}

CodecStatus encode(const TrackerPositionXy& m, CanFrame& frame) {
  return sc::pack(layout::kTrackerPositionXy, kTrackerNode,
                  Values4{m.x_m, m.y_m, double(m.sequence), 0.0}, frame);
}

CodecStatus decode(const CanFrame& frame, TrackerPositionXy& m) {
  return sc::unpack(layout::kTrackerPositionXy, MessageKind::kTrackerPositionXy, frame,
                    [&m](std::uint8_t, const Values4& v) {
                      m = {v[0], v[1], u8(v[2])};
                    });
}

CodecStatus encode(const TrackerPositionZQw& m, CanFrame& frame) {
  const Values5 v{m.z_m, m.qw, 0.0, double(m.sequence), 0.0};  // byte 5 reserved
  return sc::pack(layout::kTrackerPositionZQw, kTrackerNode, v, frame);
}

CodecStatus decode(const CanFrame& frame, TrackerPositionZQw& m) {
  return sc::unpack(layout::kTrackerPositionZQw, MessageKind::kTrackerPositionZQw, frame,
                    [&m](std::uint8_t, const Values5& v) {
                      m = {v[0], v[1], u8(v[3])};
                    });
}

CodecStatus encode(const TrackerQuaternionXyz& m, CanFrame& frame) {
  const Values5 v{m.qx, m.qy, m.qz, double(m.sequence), 0.0};
  return sc::pack(layout::kTrackerQuaternionXyz, kTrackerNode, v, frame);
}

CodecStatus decode(const CanFrame& frame, TrackerQuaternionXyz& m) {
  return sc::unpack(layout::kTrackerQuaternionXyz, MessageKind::kTrackerQuaternionXyz, frame,
                    [&m](std::uint8_t, const Values5& v) {
                      m = {v[0], v[1], v[2], u8(v[3])};
                    });
}

}  // namespace needle::can
