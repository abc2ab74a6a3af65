#include "firmware/can/codec.hpp"

#include "firmware/can/bus_layout.hpp"
#include "firmware/can/signal_codec.hpp"

namespace needle::can {
namespace {

using signal_codec::check_header;

// ---- byte order: CANopen is little endian ---------------------------------------------------
void put_u8(CanFrame& f, int at, std::uint32_t v) { f.data[at] = static_cast<std::uint8_t>(v & 0xFF); }
void put_u16(CanFrame& f, int at, std::uint32_t v) { put_u8(f, at, v); put_u8(f, at + 1, v >> 8); }
void put_u32(CanFrame& f, int at, std::uint32_t v) { put_u16(f, at, v); put_u16(f, at + 2, v >> 16); }
std::uint32_t get_u8(const CanFrame& f, int at) { return f.data[at]; }
std::uint32_t get_u16(const CanFrame& f, int at) { return get_u8(f, at) | (get_u8(f, at + 1) << 8); }
std::uint32_t get_u32(const CanFrame& f, int at) { return get_u16(f, at) | (get_u16(f, at + 2) << 16); }

CanFrame blank(std::uint32_t id, std::uint8_t length) {
  CanFrame f;
  f.id = id;
  f.length = length;
  return f;
}


bool is_sync_counter(std::uint32_t c) { return c >= 1 && c <= cia301::kSyncCounterOverflow; }

bool is_nmt_state(std::uint32_t s) {
  using cia301::NmtState;
  return s == static_cast<std::uint32_t>(NmtState::kBootUp) || s == static_cast<std::uint32_t>(NmtState::kStopped) ||
         s == static_cast<std::uint32_t>(NmtState::kOperational) ||
         s == static_cast<std::uint32_t>(NmtState::kPreOperational);
}

bool is_nmt_command(std::uint32_t c) {
  using cia301::NmtCommand;
  return c == static_cast<std::uint32_t>(NmtCommand::kStart) || c == static_cast<std::uint32_t>(NmtCommand::kStop) ||
         c == static_cast<std::uint32_t>(NmtCommand::kEnterPreOperational) ||
         c == static_cast<std::uint32_t>(NmtCommand::kResetNode) ||
         c == static_cast<std::uint32_t>(NmtCommand::kResetCommunication);
}

bool is_sdo_node(std::uint8_t node) { return is_drive_node(node) || node == kTrackerNode; }

std::uint32_t size_mask(std::uint8_t size) {
  return size >= 4 ? 0xFFFFFFFFu : ((1u << (8u * size)) - 1u);
}

}  // namespace

const char* to_string(CodecStatus status) {
  switch (status) {
    case CodecStatus::kOk: return "ok";
    case CodecStatus::kUnknownId: return "unknown identifier";
    case CodecStatus::kWrongKind: return "identifier of another message";
    case CodecStatus::kWrongLength: return "wrong length";
    case CodecStatus::kBadCrc: return "bad E2E CRC";
    case CodecStatus::kOutOfRange: return "value out of range";
    case CodecStatus::kNotFinite: return "value not finite";
    case CodecStatus::kReservedBitsSet: return "reserved bits set";
    case CodecStatus::kUnknownCommand: return "unknown command or state";
    case CodecStatus::kCount: break;
  }
  return "?";
}

const char* to_string(MessageKind kind) {
  switch (kind) {
    case MessageKind::kNmt: return "NMT";
    case MessageKind::kSync: return "SYNC";
    case MessageKind::kEmergency: return "EMCY";
    case MessageKind::kSdoRequest: return "SDO request";
    case MessageKind::kSdoResponse: return "SDO response";
    case MessageKind::kHeartbeat: return "heartbeat";
    case MessageKind::kDriveTorqueCommand: return "drive torque command";
    case MessageKind::kDrivePositionCommand: return "drive position command";
    case MessageKind::kDriveMotionFeedback: return "drive motion feedback";
    case MessageKind::kDriveStatusFeedback: return "drive status feedback";
    case MessageKind::kTrackerHeader: return "tracker header";
    case MessageKind::kTrackerPositionXy: return "tracker position xy";
    case MessageKind::kTrackerPositionZQw: return "tracker position z, qw";
    case MessageKind::kTrackerQuaternionXyz: return "tracker quaternion xyz";
    case MessageKind::kUnknown: break;
  }
  return "unknown";
}

FrameAddress classify(std::uint32_t id) {
  if (id > kMaxStandardId) return {};
  if (id == cia301::kNmtCobId) return {MessageKind::kNmt, 0};
  if (id == cia301::kSyncCobId) return {MessageKind::kSync, 0};
  const std::uint32_t function = id & 0x780u;
  const std::uint8_t node = static_cast<std::uint8_t>(id & 0x7Fu);
  const bool drive = is_drive_node(node);
  const bool tracker = node == kTrackerNode;
  switch (function) {
    case cia301::kEmcyBase:
      if (drive || tracker) return {MessageKind::kEmergency, node};
      break;
    case cia301::kTpdo1Base:
      if (drive) return {MessageKind::kDriveMotionFeedback, node};
      if (tracker) return {MessageKind::kTrackerHeader, node};
      break;
    case cia301::kTpdo2Base:
      if (drive) return {MessageKind::kDriveStatusFeedback, node};
      if (tracker) return {MessageKind::kTrackerPositionXy, node};
      break;
    case cia301::kTpdo3Base:
      if (tracker) return {MessageKind::kTrackerPositionZQw, node};
      break;
    case cia301::kTpdo4Base:
      if (tracker) return {MessageKind::kTrackerQuaternionXyz, node};
      break;
    case cia301::kRpdo1Base:
      if (drive) return {MessageKind::kDriveTorqueCommand, node};
      break;
    case cia301::kRpdo2Base:
      if (drive) return {MessageKind::kDrivePositionCommand, node};
      break;
    case cia301::kSdoTxBase:
      if (drive || tracker) return {MessageKind::kSdoResponse, node};
      break;
    case cia301::kSdoRxBase:
      if (drive || tracker) return {MessageKind::kSdoRequest, node};
      break;
    case cia301::kHeartbeatBase:
      if (drive || tracker || node == kMasterNode) return {MessageKind::kHeartbeat, node};
      break;
    default: break;
  }
  return {};
}

// ---- NMT, SYNC, heartbeat, EMCY ---------------------------------------------------------------

CodecStatus encode(const NmtMessage& m, CanFrame& frame) {
  if (!is_nmt_command(static_cast<std::uint32_t>(m.command))) return CodecStatus::kUnknownCommand;
  if (m.node > cia301::kMaxNodeId) return CodecStatus::kOutOfRange;
  CanFrame f = blank(cia301::kNmtCobId, kNmtLength);
  put_u8(f, 0, static_cast<std::uint32_t>(m.command));
  put_u8(f, 1, m.node);
  frame = f;
  return CodecStatus::kOk;
}

CodecStatus decode(const CanFrame& frame, NmtMessage& m) {
  FrameAddress a;
  CodecStatus s = check_header(frame, MessageKind::kNmt, kNmtLength, a);
  if (s != CodecStatus::kOk) return s;
  if (!is_nmt_command(get_u8(frame, 0))) return CodecStatus::kUnknownCommand;
  if (get_u8(frame, 1) > cia301::kMaxNodeId) return CodecStatus::kOutOfRange;
  m.command = static_cast<cia301::NmtCommand>(get_u8(frame, 0));
  m.node = static_cast<std::uint8_t>(get_u8(frame, 1));
  return CodecStatus::kOk;
}

CodecStatus encode(const SyncMessage& m, CanFrame& frame) {
  if (!is_sync_counter(m.counter)) return CodecStatus::kOutOfRange;
  CanFrame f = blank(cia301::kSyncCobId, kSyncLength);
  put_u8(f, 0, m.counter);
  frame = f;
  return CodecStatus::kOk;
}

CodecStatus decode(const CanFrame& frame, SyncMessage& m) {
  FrameAddress a;
  CodecStatus s = check_header(frame, MessageKind::kSync, kSyncLength, a);
  if (s != CodecStatus::kOk) return s;
  if (!is_sync_counter(get_u8(frame, 0))) return CodecStatus::kOutOfRange;
  m.counter = static_cast<std::uint8_t>(get_u8(frame, 0));
  return CodecStatus::kOk;
}

CodecStatus encode(const HeartbeatMessage& m, CanFrame& frame) {
  const std::uint32_t id = cia301::kHeartbeatBase + m.node;
  if (m.node > cia301::kMaxNodeId || classify(id).kind != MessageKind::kHeartbeat) return CodecStatus::kUnknownId;
  if (!is_nmt_state(static_cast<std::uint32_t>(m.state))) return CodecStatus::kUnknownCommand;
  CanFrame f = blank(id, kHeartbeatLength);
  put_u8(f, 0, static_cast<std::uint32_t>(m.state));
  frame = f;
  return CodecStatus::kOk;
}

CodecStatus decode(const CanFrame& frame, HeartbeatMessage& m) {
  FrameAddress a;
  CodecStatus s = check_header(frame, MessageKind::kHeartbeat, kHeartbeatLength, a);
  if (s != CodecStatus::kOk) return s;
  if ((get_u8(frame, 0) & 0x80u) != 0) return CodecStatus::kReservedBitsSet;  // toggle bit: node guarding only
  if (!is_nmt_state(get_u8(frame, 0))) return CodecStatus::kUnknownCommand;
  m.node = a.node;
  m.state = static_cast<cia301::NmtState>(get_u8(frame, 0));
  return CodecStatus::kOk;
}

CodecStatus encode(const EmergencyMessage& m, CanFrame& frame) {
  const std::uint32_t id = cia301::kEmcyBase + m.node;
  if (m.node == 0 || m.node > cia301::kMaxNodeId || classify(id).kind != MessageKind::kEmergency) {
    return CodecStatus::kUnknownId;
  }
  CanFrame f = blank(id, kEmergencyLength);
  put_u16(f, 0, m.error_code);
  put_u8(f, 2, m.error_register);
  for (int i = 0; i < 5; ++i) put_u8(f, 3 + i, m.manufacturer[static_cast<std::size_t>(i)]);
  frame = f;
  return CodecStatus::kOk;
}

CodecStatus decode(const CanFrame& frame, EmergencyMessage& m) {
  FrameAddress a;
  CodecStatus s = check_header(frame, MessageKind::kEmergency, kEmergencyLength, a);
  if (s != CodecStatus::kOk) return s;
  m.node = a.node;
  m.error_code = static_cast<std::uint16_t>(get_u16(frame, 0));
  m.error_register = static_cast<std::uint8_t>(get_u8(frame, 2));
  for (int i = 0; i < 5; ++i) m.manufacturer[static_cast<std::size_t>(i)] = frame.data[static_cast<std::size_t>(3 + i)];
  return CodecStatus::kOk;
}

// ---- SDO (expedited) --------------------------------------------------------------------------

CodecStatus encode(const SdoRequest& m, CanFrame& frame) {
  if (!is_sdo_node(m.node)) return CodecStatus::kUnknownId;
  CanFrame f = blank(cia301::kSdoRxBase + m.node, kSdoLength);
  if (m.kind == SdoRequest::Kind::kDownload) {
    if (m.size < 1 || m.size > 4) return CodecStatus::kOutOfRange;
    if ((m.value & ~size_mask(m.size)) != 0) return CodecStatus::kOutOfRange;
    // ccs=1, n = 4 - size unused bytes, e=1, s=1
    put_u8(f, 0, 0x23u | (static_cast<std::uint32_t>(4 - m.size) << 2));
    put_u32(f, 4, m.value);
  } else {
    put_u8(f, 0, cia301::sdo::kUploadRequest);
  }
  put_u16(f, 1, m.index);
  put_u8(f, 3, m.subindex);
  frame = f;
  return CodecStatus::kOk;
}

CodecStatus decode(const CanFrame& frame, SdoRequest& m) {
  FrameAddress a;
  CodecStatus s = check_header(frame, MessageKind::kSdoRequest, kSdoLength, a);
  if (s != CodecStatus::kOk) return s;
  const std::uint32_t command = get_u8(frame, 0);
  SdoRequest r;
  r.node = a.node;
  r.index = static_cast<std::uint16_t>(get_u16(frame, 1));
  r.subindex = static_cast<std::uint8_t>(get_u8(frame, 3));
  if ((command & 0xF3u) == 0x23u) {  // expedited download with size indicated
    r.kind = SdoRequest::Kind::kDownload;
    r.size = static_cast<std::uint8_t>(4 - ((command >> 2) & 0x3u));
    r.value = get_u32(frame, 4);
    if ((r.value & ~size_mask(r.size)) != 0) return CodecStatus::kReservedBitsSet;
  } else if (command == cia301::sdo::kUploadRequest) {
    r.kind = SdoRequest::Kind::kUpload;
    if (get_u32(frame, 4) != 0) return CodecStatus::kReservedBitsSet;
  } else {
    return CodecStatus::kUnknownCommand;  // segmented/block transfers are not used on this bus
  }
  m = r;
  return CodecStatus::kOk;
}

CodecStatus encode(const SdoResponse& m, CanFrame& frame) {
  if (!is_sdo_node(m.node)) return CodecStatus::kUnknownId;
  CanFrame f = blank(cia301::kSdoTxBase + m.node, kSdoLength);
  switch (m.kind) {
    case SdoResponse::Kind::kDownloadAck: put_u8(f, 0, cia301::sdo::kDownloadResponse); break;
    case SdoResponse::Kind::kUploadData:
      if (m.size < 1 || m.size > 4) return CodecStatus::kOutOfRange;
      if ((m.value & ~size_mask(m.size)) != 0) return CodecStatus::kOutOfRange;
      put_u8(f, 0, 0x43u | (static_cast<std::uint32_t>(4 - m.size) << 2));
      put_u32(f, 4, m.value);
      break;
    case SdoResponse::Kind::kAbort:
      put_u8(f, 0, cia301::sdo::kAbort);
      put_u32(f, 4, m.value);
      break;
  }
  put_u16(f, 1, m.index);
  put_u8(f, 3, m.subindex);
  frame = f;
  return CodecStatus::kOk;
}

CodecStatus decode(const CanFrame& frame, SdoResponse& m) {
  FrameAddress a;
  CodecStatus s = check_header(frame, MessageKind::kSdoResponse, kSdoLength, a);
  if (s != CodecStatus::kOk) return s;
  const std::uint32_t command = get_u8(frame, 0);
  SdoResponse r;
  r.node = a.node;
  r.index = static_cast<std::uint16_t>(get_u16(frame, 1));
  r.subindex = static_cast<std::uint8_t>(get_u8(frame, 3));
  r.value = get_u32(frame, 4);
  if (command == cia301::sdo::kDownloadResponse) {
    r.kind = SdoResponse::Kind::kDownloadAck;
    if (r.value != 0) return CodecStatus::kReservedBitsSet;  // bytes 4..7 reserved (CiA 301)
  } else if ((command & 0xF3u) == 0x43u) {
    r.kind = SdoResponse::Kind::kUploadData;
    r.size = static_cast<std::uint8_t>(4 - ((command >> 2) & 0x3u));
    if ((r.value & ~size_mask(r.size)) != 0) return CodecStatus::kReservedBitsSet;
  } else if (command == cia301::sdo::kAbort) {
    r.kind = SdoResponse::Kind::kAbort;
  } else {
    return CodecStatus::kUnknownCommand;
  }
  m = r;
  return CodecStatus::kOk;
}

// ---- process data: the generated layouts (codegen/can/frame_table.json) -----------------------

namespace sc = signal_codec;
using Values4 = std::array<double, 4>;
using Values5 = std::array<double, 5>;
template <typename T> std::uint16_t u16(T v) { return static_cast<std::uint16_t>(v); }
template <typename T> std::uint8_t u8(T v) { return static_cast<std::uint8_t>(v); }

CodecStatus encode(const DriveTorqueCommand& m, CanFrame& frame) {
  const Values4 v{double(m.controlword), m.target_torque_Nm, double(m.sync_counter), 0.0};
  return sc::pack(layout::kDriveTorqueCommand, m.node, v, frame);
}

CodecStatus decode(const CanFrame& frame, DriveTorqueCommand& m) {
  return sc::unpack(layout::kDriveTorqueCommand, MessageKind::kDriveTorqueCommand, frame,
                    [&m](std::uint8_t node, const Values4& v) { m = {node, u16(v[0]), v[1], u8(v[2])}; });
}

CodecStatus encode(const DrivePositionCommand& m, CanFrame& frame) {
  const Values4 v{double(m.controlword), m.target_position_rad, double(m.sync_counter), 0.0};
  return sc::pack(layout::kDrivePositionCommand, m.node, v, frame);
}

CodecStatus decode(const CanFrame& frame, DrivePositionCommand& m) {
  return sc::unpack(layout::kDrivePositionCommand, MessageKind::kDrivePositionCommand, frame,
                    [&m](std::uint8_t node, const Values4& v) { m = {node, u16(v[0]), v[1], u8(v[2])}; });
}

CodecStatus encode(const DriveMotionFeedback& m, CanFrame& frame) {
  const Values4 v{m.position_rad, m.velocity_rad_s, double(m.sync_counter), 0.0};
  return sc::pack(layout::kDriveMotionFeedback, m.node, v, frame);
}

CodecStatus decode(const CanFrame& frame, DriveMotionFeedback& m) {
  return sc::unpack(layout::kDriveMotionFeedback, MessageKind::kDriveMotionFeedback, frame,
                    [&m](std::uint8_t node, const Values4& v) { m = {node, v[0], v[1], u8(v[2])}; });
}

CodecStatus encode(const DriveStatusFeedback& m, CanFrame& frame) {
  const std::array<double, 6> v{double(m.statusword), m.torque_Nm,        double(m.mode_display),
                                double(m.error_register), double(m.sync_counter), 0.0};
  return sc::pack(layout::kDriveStatusFeedback, m.node, v, frame);
}

CodecStatus decode(const CanFrame& frame, DriveStatusFeedback& m) {
  return sc::unpack(layout::kDriveStatusFeedback, MessageKind::kDriveStatusFeedback, frame,
                    [&m](std::uint8_t node, const std::array<double, 6>& v) {
                      m = {node, u16(v[0]), v[1], static_cast<std::int8_t>(v[2]), u8(v[3]), u8(v[4])};
                    });
}

// Tracker pose sample: four frames sharing one sequence number, all sent by the tracker node.
CodecStatus encode(const TrackerHeader& m, CanFrame& frame) {
  const std::array<double, 7> v{double(m.timestamp_us), double(m.flags & 1u),        double((m.flags >> 1) & 1u),
                                double(m.flags >> 2),   m.fit_rms_m, double(m.sequence), 0.0};
  return sc::pack(layout::kTrackerHeader, kTrackerNode, v, frame);
}

CodecStatus decode(const CanFrame& frame, TrackerHeader& m) {
  return sc::unpack(layout::kTrackerHeader, MessageKind::kTrackerHeader, frame,
                    [&m](std::uint8_t, const std::array<double, 7>& v) {
                      m = {static_cast<std::uint32_t>(v[0]), u8(u8(v[1]) | (u8(v[2]) << 1)), v[4], u8(v[5])};
                    });
}

CodecStatus encode(const TrackerPositionXy& m, CanFrame& frame) {
  return sc::pack(layout::kTrackerPositionXy, kTrackerNode, Values4{m.x_m, m.y_m, double(m.sequence), 0.0}, frame);
}

CodecStatus decode(const CanFrame& frame, TrackerPositionXy& m) {
  return sc::unpack(layout::kTrackerPositionXy, MessageKind::kTrackerPositionXy, frame,
                    [&m](std::uint8_t, const Values4& v) { m = {v[0], v[1], u8(v[2])}; });
}

CodecStatus encode(const TrackerPositionZQw& m, CanFrame& frame) {
  const Values5 v{m.z_m, m.qw, 0.0, double(m.sequence), 0.0};  // byte 5 reserved
  return sc::pack(layout::kTrackerPositionZQw, kTrackerNode, v, frame);
}

CodecStatus decode(const CanFrame& frame, TrackerPositionZQw& m) {
  return sc::unpack(layout::kTrackerPositionZQw, MessageKind::kTrackerPositionZQw, frame,
                    [&m](std::uint8_t, const Values5& v) { m = {v[0], v[1], u8(v[3])}; });
}

CodecStatus encode(const TrackerQuaternionXyz& m, CanFrame& frame) {
  const Values5 v{m.qx, m.qy, m.qz, double(m.sequence), 0.0};
  return sc::pack(layout::kTrackerQuaternionXyz, kTrackerNode, v, frame);
}

CodecStatus decode(const CanFrame& frame, TrackerQuaternionXyz& m) {
  return sc::unpack(layout::kTrackerQuaternionXyz, MessageKind::kTrackerQuaternionXyz, frame,
                    [&m](std::uint8_t, const Values5& v) { m = {v[0], v[1], v[2], u8(v[3])}; });
}

}  // namespace needle::can
