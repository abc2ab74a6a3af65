#include "firmware/can/codec.hpp"

#include "firmware/can/bus_layout.hpp"
#include "firmware/can/e2e.hpp"

namespace needle::can {
namespace {

// ---- byte order: CANopen is little endian ---------------------------------------------------
void put_u8(CanFrame& f, int at, std::uint32_t v) { f.data[at] = static_cast<std::uint8_t>(v & 0xFF); }
void put_u16(CanFrame& f, int at, std::uint32_t v) { put_u8(f, at, v); put_u8(f, at + 1, v >> 8); }
void put_u24(CanFrame& f, int at, std::uint32_t v) { put_u16(f, at, v); put_u8(f, at + 2, v >> 16); }
void put_u32(CanFrame& f, int at, std::uint32_t v) { put_u16(f, at, v); put_u16(f, at + 2, v >> 16); }
std::uint32_t get_u8(const CanFrame& f, int at) { return f.data[at]; }
std::uint32_t get_u16(const CanFrame& f, int at) { return get_u8(f, at) | (get_u8(f, at + 1) << 8); }
std::uint32_t get_u24(const CanFrame& f, int at) { return get_u16(f, at) | (get_u8(f, at + 2) << 16); }
std::uint32_t get_u32(const CanFrame& f, int at) { return get_u16(f, at) | (get_u16(f, at + 2) << 16); }
std::int32_t get_i16(const CanFrame& f, int at) { return static_cast<std::int16_t>(get_u16(f, at)); }
std::int32_t get_i24(const CanFrame& f, int at) {
  const std::uint32_t raw = get_u24(f, at);
  return (raw & 0x800000u) != 0 ? static_cast<std::int32_t>(raw | 0xFF000000u) : static_cast<std::int32_t>(raw);
}
std::int32_t get_i32(const CanFrame& f, int at) { return static_cast<std::int32_t>(get_u32(f, at)); }

bool is_finite(double v) { return v == v && v - v == 0.0; }  // false for NaN and +-inf
double magnitude(double v) { return v < 0.0 ? -v : v; }
std::int32_t round_to_int(double v) {
  return v >= 0.0 ? static_cast<std::int32_t>(v + 0.5) : -static_cast<std::int32_t>(-v + 0.5);
}

// Physical value -> raw integer of `lsb` units, refusing non-finite and out-of-range values.
CodecStatus to_raw(double value, double lsb, double limit, std::int32_t& raw) {
  if (!is_finite(value)) return CodecStatus::kNotFinite;
  if (magnitude(value) > limit) return CodecStatus::kOutOfRange;
  raw = round_to_int(value / lsb);
  return CodecStatus::kOk;
}

// Quaternion component: 2^-15 units, +1 saturates to 32767 (error 3e-5).
CodecStatus quaternion_to_raw(double value, std::int32_t& raw) {
  if (!is_finite(value)) return CodecStatus::kNotFinite;
  if (magnitude(value) > 1.0 + limit::kQuaternionNormTolerance) return CodecStatus::kOutOfRange;
  raw = round_to_int(value / scale::kQuaternion);
  if (raw > 32767) raw = 32767;
  if (raw < -32768) raw = -32768;
  return CodecStatus::kOk;
}

CanFrame blank(std::uint32_t id, std::uint8_t length) {
  CanFrame f;
  f.id = id;
  f.length = length;
  return f;
}

CodecStatus check_header(const CanFrame& frame, MessageKind kind, std::uint8_t length, FrameAddress& address) {
  address = classify(frame.id);
  if (address.kind == MessageKind::kUnknown) return CodecStatus::kUnknownId;
  if (address.kind != kind) return CodecStatus::kWrongKind;
  if (frame.length != length) return CodecStatus::kWrongLength;
  return CodecStatus::kOk;
}

CodecStatus check_protected(const CanFrame& frame, MessageKind kind, std::uint8_t length, FrameAddress& address) {
  const CodecStatus status = check_header(frame, kind, length, address);
  if (status != CodecStatus::kOk) return status;
  return e2e::check(frame) ? CodecStatus::kOk : CodecStatus::kBadCrc;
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

// ---- drive process data -----------------------------------------------------------------------

CodecStatus encode(const DriveTorqueCommand& m, CanFrame& frame) {
  if (!is_drive_node(m.node)) return CodecStatus::kUnknownId;
  if (!is_sync_counter(m.sync_counter)) return CodecStatus::kOutOfRange;
  std::int32_t torque = 0;
  const CodecStatus s = to_raw(m.target_torque_Nm, scale::kTargetTorque_Nm, limit::kTorque_Nm, torque);
  if (s != CodecStatus::kOk) return s;
  CanFrame f = blank(drive_torque_command_id(m.node), kDriveTorqueCommandLength);
  put_u16(f, 0, m.controlword);
  put_u24(f, 2, static_cast<std::uint32_t>(torque));
  put_u8(f, 5, m.sync_counter);
  e2e::protect(f);
  frame = f;
  return CodecStatus::kOk;
}

CodecStatus decode(const CanFrame& frame, DriveTorqueCommand& m) {
  FrameAddress a;
  CodecStatus s = check_protected(frame, MessageKind::kDriveTorqueCommand, kDriveTorqueCommandLength, a);
  if (s != CodecStatus::kOk) return s;
  const double torque = get_i24(frame, 2) * scale::kTargetTorque_Nm;
  if (magnitude(torque) > limit::kTorque_Nm) return CodecStatus::kOutOfRange;
  if (!is_sync_counter(get_u8(frame, 5))) return CodecStatus::kOutOfRange;
  m.node = a.node;
  m.controlword = static_cast<std::uint16_t>(get_u16(frame, 0));
  m.target_torque_Nm = torque;
  m.sync_counter = static_cast<std::uint8_t>(get_u8(frame, 5));
  return CodecStatus::kOk;
}

CodecStatus encode(const DrivePositionCommand& m, CanFrame& frame) {
  if (!is_drive_node(m.node)) return CodecStatus::kUnknownId;
  if (!is_sync_counter(m.sync_counter)) return CodecStatus::kOutOfRange;
  std::int32_t position = 0;
  const CodecStatus s = to_raw(m.target_position_rad, scale::kPosition_rad, limit::kPosition_rad, position);
  if (s != CodecStatus::kOk) return s;
  CanFrame f = blank(drive_position_command_id(m.node), kDrivePositionCommandLength);
  put_u16(f, 0, m.controlword);
  put_u32(f, 2, static_cast<std::uint32_t>(position));
  put_u8(f, 6, m.sync_counter);
  e2e::protect(f);
  frame = f;
  return CodecStatus::kOk;
}

CodecStatus decode(const CanFrame& frame, DrivePositionCommand& m) {
  FrameAddress a;
  CodecStatus s = check_protected(frame, MessageKind::kDrivePositionCommand, kDrivePositionCommandLength, a);
  if (s != CodecStatus::kOk) return s;
  const double position = get_i32(frame, 2) * scale::kPosition_rad;
  if (magnitude(position) > limit::kPosition_rad) return CodecStatus::kOutOfRange;
  if (!is_sync_counter(get_u8(frame, 6))) return CodecStatus::kOutOfRange;
  m.node = a.node;
  m.controlword = static_cast<std::uint16_t>(get_u16(frame, 0));
  m.target_position_rad = position;
  m.sync_counter = static_cast<std::uint8_t>(get_u8(frame, 6));
  return CodecStatus::kOk;
}

CodecStatus encode(const DriveMotionFeedback& m, CanFrame& frame) {
  if (!is_drive_node(m.node)) return CodecStatus::kUnknownId;
  if (!is_sync_counter(m.sync_counter)) return CodecStatus::kOutOfRange;
  std::int32_t position = 0, velocity = 0;
  CodecStatus s = to_raw(m.position_rad, scale::kPosition_rad, limit::kPosition_rad, position);
  if (s != CodecStatus::kOk) return s;
  s = to_raw(m.velocity_rad_s, scale::kVelocity_rad_s, limit::kVelocity_rad_s, velocity);
  if (s != CodecStatus::kOk) return s;
  CanFrame f = blank(drive_motion_feedback_id(m.node), kDriveMotionFeedbackLength);
  put_u32(f, 0, static_cast<std::uint32_t>(position));
  put_u16(f, 4, static_cast<std::uint32_t>(velocity));
  put_u8(f, 6, m.sync_counter);
  e2e::protect(f);
  frame = f;
  return CodecStatus::kOk;
}

CodecStatus decode(const CanFrame& frame, DriveMotionFeedback& m) {
  FrameAddress a;
  CodecStatus s = check_protected(frame, MessageKind::kDriveMotionFeedback, kDriveMotionFeedbackLength, a);
  if (s != CodecStatus::kOk) return s;
  const double position = get_i32(frame, 0) * scale::kPosition_rad;
  const double velocity = get_i16(frame, 4) * scale::kVelocity_rad_s;
  if (magnitude(position) > limit::kPosition_rad || magnitude(velocity) > limit::kVelocity_rad_s) {
    return CodecStatus::kOutOfRange;
  }
  if (!is_sync_counter(get_u8(frame, 6))) return CodecStatus::kOutOfRange;
  m.node = a.node;
  m.position_rad = position;
  m.velocity_rad_s = velocity;
  m.sync_counter = static_cast<std::uint8_t>(get_u8(frame, 6));
  return CodecStatus::kOk;
}

CodecStatus encode(const DriveStatusFeedback& m, CanFrame& frame) {
  if (!is_drive_node(m.node)) return CodecStatus::kUnknownId;
  if (!is_sync_counter(m.sync_counter)) return CodecStatus::kOutOfRange;
  std::int32_t torque = 0;
  const CodecStatus s = to_raw(m.torque_Nm, scale::kTorque_Nm, limit::kTorque_Nm, torque);
  if (s != CodecStatus::kOk) return s;
  CanFrame f = blank(drive_status_feedback_id(m.node), kDriveStatusFeedbackLength);
  put_u16(f, 0, m.statusword);
  put_u16(f, 2, static_cast<std::uint32_t>(torque));
  put_u8(f, 4, static_cast<std::uint8_t>(m.mode_display));
  put_u8(f, 5, m.error_register);
  put_u8(f, 6, m.sync_counter);
  e2e::protect(f);
  frame = f;
  return CodecStatus::kOk;
}

CodecStatus decode(const CanFrame& frame, DriveStatusFeedback& m) {
  FrameAddress a;
  CodecStatus s = check_protected(frame, MessageKind::kDriveStatusFeedback, kDriveStatusFeedbackLength, a);
  if (s != CodecStatus::kOk) return s;
  const double torque = get_i16(frame, 2) * scale::kTorque_Nm;
  if (magnitude(torque) > limit::kTorque_Nm) return CodecStatus::kOutOfRange;
  if (!is_sync_counter(get_u8(frame, 6))) return CodecStatus::kOutOfRange;
  m.node = a.node;
  m.statusword = static_cast<std::uint16_t>(get_u16(frame, 0));
  m.torque_Nm = torque;
  m.mode_display = static_cast<std::int8_t>(get_u8(frame, 4));
  m.error_register = static_cast<std::uint8_t>(get_u8(frame, 5));
  m.sync_counter = static_cast<std::uint8_t>(get_u8(frame, 6));
  return CodecStatus::kOk;
}

// ---- tracker pose sample (four frames sharing one sequence number) -------------------------------

CodecStatus encode(const TrackerHeader& m, CanFrame& frame) {
  if ((m.flags & ~tracker_flags::kDefined) != 0) return CodecStatus::kReservedBitsSet;
  std::int32_t rms = 0;
  if (!is_finite(m.fit_rms_m)) return CodecStatus::kNotFinite;
  if (m.fit_rms_m < 0.0 || m.fit_rms_m > limit::kTrackerFitRms_m + 0.5 * scale::kTrackerFitRms_m) {
    return CodecStatus::kOutOfRange;
  }
  rms = round_to_int(m.fit_rms_m / scale::kTrackerFitRms_m);
  CanFrame f = blank(kTrackerHeaderId, kTrackerFrameLength);
  put_u32(f, 0, m.timestamp_us);
  put_u8(f, 4, m.flags);
  put_u8(f, 5, static_cast<std::uint32_t>(rms));
  put_u8(f, 6, m.sequence);
  e2e::protect(f);
  frame = f;
  return CodecStatus::kOk;
}

CodecStatus decode(const CanFrame& frame, TrackerHeader& m) {
  FrameAddress a;
  CodecStatus s = check_protected(frame, MessageKind::kTrackerHeader, kTrackerFrameLength, a);
  if (s != CodecStatus::kOk) return s;
  if ((get_u8(frame, 4) & ~static_cast<std::uint32_t>(tracker_flags::kDefined)) != 0) {
    return CodecStatus::kReservedBitsSet;
  }
  m.timestamp_us = get_u32(frame, 0);
  m.flags = static_cast<std::uint8_t>(get_u8(frame, 4));
  m.fit_rms_m = get_u8(frame, 5) * scale::kTrackerFitRms_m;
  m.sequence = static_cast<std::uint8_t>(get_u8(frame, 6));
  return CodecStatus::kOk;
}

CodecStatus encode(const TrackerPositionXy& m, CanFrame& frame) {
  std::int32_t x = 0, y = 0;
  CodecStatus s = to_raw(m.x_m, scale::kTrackerPosition_m, limit::kTrackerPosition_m, x);
  if (s != CodecStatus::kOk) return s;
  s = to_raw(m.y_m, scale::kTrackerPosition_m, limit::kTrackerPosition_m, y);
  if (s != CodecStatus::kOk) return s;
  CanFrame f = blank(kTrackerPositionXyId, kTrackerFrameLength);
  put_u24(f, 0, static_cast<std::uint32_t>(x));
  put_u24(f, 3, static_cast<std::uint32_t>(y));
  put_u8(f, 6, m.sequence);
  e2e::protect(f);
  frame = f;
  return CodecStatus::kOk;
}

CodecStatus decode(const CanFrame& frame, TrackerPositionXy& m) {
  FrameAddress a;
  CodecStatus s = check_protected(frame, MessageKind::kTrackerPositionXy, kTrackerFrameLength, a);
  if (s != CodecStatus::kOk) return s;
  const double x = get_i24(frame, 0) * scale::kTrackerPosition_m;
  const double y = get_i24(frame, 3) * scale::kTrackerPosition_m;
  if (magnitude(x) > limit::kTrackerPosition_m || magnitude(y) > limit::kTrackerPosition_m) {
    return CodecStatus::kOutOfRange;
  }
  m.x_m = x;
  m.y_m = y;
  m.sequence = static_cast<std::uint8_t>(get_u8(frame, 6));
  return CodecStatus::kOk;
}

CodecStatus encode(const TrackerPositionZQw& m, CanFrame& frame) {
  std::int32_t z = 0, qw = 0;
  CodecStatus s = to_raw(m.z_m, scale::kTrackerPosition_m, limit::kTrackerPosition_m, z);
  if (s != CodecStatus::kOk) return s;
  s = quaternion_to_raw(m.qw, qw);
  if (s != CodecStatus::kOk) return s;
  CanFrame f = blank(kTrackerPositionZQwId, kTrackerFrameLength);
  put_u24(f, 0, static_cast<std::uint32_t>(z));
  put_u16(f, 3, static_cast<std::uint32_t>(qw));
  put_u8(f, 5, 0);  // reserved
  put_u8(f, 6, m.sequence);
  e2e::protect(f);
  frame = f;
  return CodecStatus::kOk;
}

CodecStatus decode(const CanFrame& frame, TrackerPositionZQw& m) {
  FrameAddress a;
  CodecStatus s = check_protected(frame, MessageKind::kTrackerPositionZQw, kTrackerFrameLength, a);
  if (s != CodecStatus::kOk) return s;
  if (get_u8(frame, 5) != 0) return CodecStatus::kReservedBitsSet;
  const double z = get_i24(frame, 0) * scale::kTrackerPosition_m;
  if (magnitude(z) > limit::kTrackerPosition_m) return CodecStatus::kOutOfRange;
  m.z_m = z;
  m.qw = get_i16(frame, 3) * scale::kQuaternion;
  m.sequence = static_cast<std::uint8_t>(get_u8(frame, 6));
  return CodecStatus::kOk;
}

CodecStatus encode(const TrackerQuaternionXyz& m, CanFrame& frame) {
  std::int32_t q[3] = {0, 0, 0};
  const double v[3] = {m.qx, m.qy, m.qz};
  for (int i = 0; i < 3; ++i) {
    const CodecStatus s = quaternion_to_raw(v[i], q[i]);
    if (s != CodecStatus::kOk) return s;
  }
  CanFrame f = blank(kTrackerQuaternionXyzId, kTrackerFrameLength);
  for (int i = 0; i < 3; ++i) put_u16(f, 2 * i, static_cast<std::uint32_t>(q[i]));
  put_u8(f, 6, m.sequence);
  e2e::protect(f);
  frame = f;
  return CodecStatus::kOk;
}

CodecStatus decode(const CanFrame& frame, TrackerQuaternionXyz& m) {
  FrameAddress a;
  CodecStatus s = check_protected(frame, MessageKind::kTrackerQuaternionXyz, kTrackerFrameLength, a);
  if (s != CodecStatus::kOk) return s;
  m.qx = get_i16(frame, 0) * scale::kQuaternion;
  m.qy = get_i16(frame, 2) * scale::kQuaternion;
  m.qz = get_i16(frame, 4) * scale::kQuaternion;
  m.sequence = static_cast<std::uint8_t>(get_u8(frame, 6));
  return CodecStatus::kOk;
}

}  // namespace needle::can
