// Fuzz target: a stream of CAN frames through every decoder of firmware/can/codec.hpp, the E2E
// check, the tracker sample assembler and the CiA 402 state machines.
//
// Input: byte 0 = mode (bit 0: seal the E2E CRC of frames on protected identifiers, so mutations
// reach the value checks behind the CRC), then records of
//   id (2 bytes, little endian; up to 0xFFFF so identifiers beyond 11 bits occur; 0xFFFF resets
//   the tracker assembler), control (1 byte: low nibble = DLC 0..15, high nibble = side inputs of
//   the state machines), data (min(DLC, 8) bytes; bytes beyond the DLC are zero, as on the bus).
//
// Invariants: at most one decoder accepts a frame, and only the one classify() names; a rejected
// frame leaves the message untouched; an accepted frame's values are finite and in the protocol
// range and re-encode to the same frame; the E2E CRC catches every single-bit error; the
// assembler delivers only complete, normalised, newer samples and its counters only grow; the
// drive state machine's statusword always codes its state.
#include <cmath>
#include <cstring>
#include <type_traits>

#include "firmware/can/bus_layout.hpp"
#include "firmware/can/cia402.hpp"
#include "firmware/can/cia402_drive.hpp"
#include "firmware/can/codec.hpp"
#include "firmware/can/e2e.hpp"
#include "firmware/can/tracker_assembler.hpp"
#include "tests/fuzz/fuzz_check.hpp"
#include "tests/fuzz/fuzz_targets.hpp"

namespace needle::fuzz {
namespace {

using namespace needle::can;

constexpr std::uint32_t kResetAssemblerId = 0xFFFF;
constexpr std::uint8_t kPoison = 0xA5;

bool finite_within(double v, double limit) { return std::isfinite(v) && std::fabs(v) <= limit; }
bool is_sync_counter(std::uint8_t c) { return c >= 1 && c <= cia301::kSyncCounterOverflow; }

bool is_protected(MessageKind kind) {
  switch (kind) {
    case MessageKind::kDriveTorqueCommand:
    case MessageKind::kDrivePositionCommand:
    case MessageKind::kDriveMotionFeedback:
    case MessageKind::kDriveStatusFeedback:
    case MessageKind::kTrackerHeader:
    case MessageKind::kTrackerPositionXy:
    case MessageKind::kTrackerPositionZQw:
    case MessageKind::kTrackerQuaternionXyz:
      return true;
    default:
      return false;
  }
}

// ---- value checks of accepted messages (bus_layout.hpp `limit`) ------------------------------
std::uint8_t node_of(const CanFrame& frame) { return static_cast<std::uint8_t>(frame.id & 0x7Fu); }

void check_values(const CanFrame&, const NmtMessage& m) {
  NEEDLE_FUZZ_CHECK(m.node <= cia301::kMaxNodeId);
}
void check_values(const CanFrame&, const SyncMessage& m) {
  NEEDLE_FUZZ_CHECK(is_sync_counter(m.counter));
}
void check_values(const CanFrame& f, const HeartbeatMessage& m) {
  NEEDLE_FUZZ_CHECK(m.node == node_of(f));
  NEEDLE_FUZZ_CHECK(m.state == cia301::NmtState::kBootUp || m.state == cia301::NmtState::kStopped ||
                    m.state == cia301::NmtState::kOperational ||
                    m.state == cia301::NmtState::kPreOperational);
}
void check_values(const CanFrame& f, const EmergencyMessage& m) {
  NEEDLE_FUZZ_CHECK(m.node == node_of(f));
}
void check_values(const CanFrame& f, const SdoRequest& m) {
  NEEDLE_FUZZ_CHECK(m.node == node_of(f));
  if (m.kind == SdoRequest::Kind::kDownload) NEEDLE_FUZZ_CHECK(m.size >= 1 && m.size <= 4);
}
void check_values(const CanFrame& f, const SdoResponse& m) {
  NEEDLE_FUZZ_CHECK(m.node == node_of(f));
  if (m.kind == SdoResponse::Kind::kUploadData) NEEDLE_FUZZ_CHECK(m.size >= 1 && m.size <= 4);
}
void check_values(const CanFrame& f, const DriveTorqueCommand& m) {
  NEEDLE_FUZZ_CHECK(m.node == node_of(f) && is_drive_node(m.node));
  NEEDLE_FUZZ_CHECK(finite_within(m.target_torque_Nm, limit::kTorque_Nm));
  NEEDLE_FUZZ_CHECK(is_sync_counter(m.sync_counter));
}
void check_values(const CanFrame& f, const DrivePositionCommand& m) {
  NEEDLE_FUZZ_CHECK(m.node == node_of(f) && is_drive_node(m.node));
  NEEDLE_FUZZ_CHECK(finite_within(m.target_position_rad, limit::kPosition_rad));
  NEEDLE_FUZZ_CHECK(is_sync_counter(m.sync_counter));
}
void check_values(const CanFrame& f, const DriveMotionFeedback& m) {
  NEEDLE_FUZZ_CHECK(m.node == node_of(f) && is_drive_node(m.node));
  NEEDLE_FUZZ_CHECK(finite_within(m.position_rad, limit::kPosition_rad));
  NEEDLE_FUZZ_CHECK(finite_within(m.velocity_rad_s, limit::kVelocity_rad_s));
  NEEDLE_FUZZ_CHECK(is_sync_counter(m.sync_counter));
}
void check_values(const CanFrame& f, const DriveStatusFeedback& m) {
  NEEDLE_FUZZ_CHECK(m.node == node_of(f) && is_drive_node(m.node));
  NEEDLE_FUZZ_CHECK(finite_within(m.torque_Nm, limit::kTorque_Nm));
  NEEDLE_FUZZ_CHECK(is_sync_counter(m.sync_counter));
}
void check_values(const CanFrame&, const TrackerHeader& m) {
  NEEDLE_FUZZ_CHECK((m.flags & ~tracker_flags::kDefined) == 0);
  NEEDLE_FUZZ_CHECK(std::isfinite(m.fit_rms_m) && m.fit_rms_m >= 0.0 &&
                    m.fit_rms_m <= limit::kTrackerFitRms_m + 0.5 * scale::kTrackerFitRms_m);
}
void check_values(const CanFrame&, const TrackerPositionXy& m) {
  NEEDLE_FUZZ_CHECK(finite_within(m.x_m, limit::kTrackerPosition_m) &&
                    finite_within(m.y_m, limit::kTrackerPosition_m));
}
void check_values(const CanFrame&, const TrackerPositionZQw& m) {
  NEEDLE_FUZZ_CHECK(finite_within(m.z_m, limit::kTrackerPosition_m) && finite_within(m.qw, 1.0));
}
void check_values(const CanFrame&, const TrackerQuaternionXyz& m) {
  NEEDLE_FUZZ_CHECK(finite_within(m.qx, 1.0) && finite_within(m.qy, 1.0) &&
                    finite_within(m.qz, 1.0));
}

// Decodes `frame` as an M. Returns true when accepted (then `out` holds the message).
template <class M>
bool try_decoder(const CanFrame& frame, MessageKind kind, M& out) {
  static_assert(std::is_trivially_copyable_v<M>, "poisoning needs a trivially copyable message");
  M m;
  std::memset(static_cast<void*>(&m), kPoison, sizeof m);
  M before;
  std::memcpy(static_cast<void*>(&before), &m, sizeof m);
  const CodecStatus status = decode(frame, m);
  NEEDLE_FUZZ_CHECK(status < CodecStatus::kCount);
  NEEDLE_FUZZ_CHECK(to_string(status) != nullptr);
  if (status != CodecStatus::kOk) {
    // codec.hpp: the message is written only when the status is kOk.
    NEEDLE_FUZZ_CHECK(std::memcmp(&m, &before, sizeof m) == 0);
    return false;
  }
  NEEDLE_FUZZ_CHECK(classify(frame.id).kind == kind);
  NEEDLE_FUZZ_CHECK(frame.length <= kMaxDataLength);
  if (is_protected(kind)) NEEDLE_FUZZ_CHECK(e2e::check(frame));
  check_values(frame, m);
  // An accepted frame is exactly what the encoder makes of the decoded message.
  CanFrame again;
  again.id = 0xFFFFFFFFu;
  NEEDLE_FUZZ_CHECK(encode(m, again) == CodecStatus::kOk);
  NEEDLE_FUZZ_CHECK(again == frame);
  for (std::size_t i = again.length; i < kMaxDataLength; ++i) NEEDLE_FUZZ_CHECK(again.data[i] == 0);
  out = m;
  return true;
}

// The E2E CRC: protect/check agree, and every single-bit error of a protected frame is caught.
void check_e2e(const CanFrame& frame) {
  CanFrame sealed = frame;
  e2e::protect(sealed);
  const bool protectable = frame.length >= 2 && frame.length <= kMaxDataLength;
  NEEDLE_FUZZ_CHECK(e2e::check(sealed) == protectable);
  if (e2e::check(frame)) NEEDLE_FUZZ_CHECK(sealed == frame);
  if (!protectable || frame.id > kMaxStandardId) return;
  // The bit to flip: 11 identifier bits, then every data bit up to and including the CRC.
  std::uint32_t mix = frame.id;
  for (std::uint8_t i = 0; i < frame.length; ++i) mix = mix * 31u + frame.data[i];
  const std::uint32_t bit = mix % (11u + 8u * frame.length);
  CanFrame flipped = sealed;
  if (bit < 11) {
    flipped.id ^= 1u << bit;
  } else {
    flipped.data[(bit - 11) / 8] =
        static_cast<std::uint8_t>(flipped.data[(bit - 11) / 8] ^ (1u << ((bit - 11) % 8)));
  }
  NEEDLE_FUZZ_CHECK(!e2e::check(flipped));
}

struct Decoded {
  NmtMessage nmt;
  SyncMessage sync;
  HeartbeatMessage heartbeat;
  EmergencyMessage emcy;
  SdoRequest sdo_request;
  SdoResponse sdo_response;
  DriveTorqueCommand torque;
  DrivePositionCommand position;
  DriveMotionFeedback motion;
  DriveStatusFeedback status;
  TrackerHeader header;
  TrackerPositionXy xy;
  TrackerPositionZQw zqw;
  TrackerQuaternionXyz qxyz;
};

// Every decoder on every frame: type confusion between messages must be impossible.
MessageKind decode_all(const CanFrame& frame, Decoded& d) {
  int accepted = 0;
  MessageKind kind = MessageKind::kUnknown;
  auto note = [&](bool ok, MessageKind k) {
    if (!ok) return;
    ++accepted;
    kind = k;
  };
  note(try_decoder(frame, MessageKind::kNmt, d.nmt), MessageKind::kNmt);
  note(try_decoder(frame, MessageKind::kSync, d.sync), MessageKind::kSync);
  note(try_decoder(frame, MessageKind::kHeartbeat, d.heartbeat), MessageKind::kHeartbeat);
  note(try_decoder(frame, MessageKind::kEmergency, d.emcy), MessageKind::kEmergency);
  note(try_decoder(frame, MessageKind::kSdoRequest, d.sdo_request), MessageKind::kSdoRequest);
  note(try_decoder(frame, MessageKind::kSdoResponse, d.sdo_response), MessageKind::kSdoResponse);
  note(try_decoder(frame, MessageKind::kDriveTorqueCommand, d.torque),
       MessageKind::kDriveTorqueCommand);
  note(try_decoder(frame, MessageKind::kDrivePositionCommand, d.position),
       MessageKind::kDrivePositionCommand);
  note(try_decoder(frame, MessageKind::kDriveMotionFeedback, d.motion),
       MessageKind::kDriveMotionFeedback);
  note(try_decoder(frame, MessageKind::kDriveStatusFeedback, d.status),
       MessageKind::kDriveStatusFeedback);
  note(try_decoder(frame, MessageKind::kTrackerHeader, d.header), MessageKind::kTrackerHeader);
  note(try_decoder(frame, MessageKind::kTrackerPositionXy, d.xy), MessageKind::kTrackerPositionXy);
  note(try_decoder(frame, MessageKind::kTrackerPositionZQw, d.zqw),
       MessageKind::kTrackerPositionZQw);
  note(try_decoder(frame, MessageKind::kTrackerQuaternionXyz, d.qxyz),
       MessageKind::kTrackerQuaternionXyz);
  NEEDLE_FUZZ_CHECK(accepted <= 1);
  return kind;
}

// ---- tracker assembler ---------------------------------------------------------------------
struct AssemblerWatch {
  TrackerAssembler assembler;
  bool have_last = false;
  std::uint8_t last_sequence = 0;
  std::uint32_t last_timestamp_us = 0;

  static std::uint32_t frame_rejects(const TrackerCounters& c) {
    std::uint32_t sum = c.rejects.stale;
    for (int i = 0; i < static_cast<int>(CodecStatus::kCount); ++i) sum += c.rejects.by_status[i];
    return sum;
  }

  void reset() {
    assembler.reset();
    have_last = false;
    const TrackerCounters& c = assembler.counters();
    NEEDLE_FUZZ_CHECK(c.samples == 0 && c.incomplete == 0 && c.bad_quaternion == 0 &&
                      c.rejects.total() == 0);
  }

  void feed(const CanFrame& frame) {
    const TrackerCounters before = assembler.counters();
    TrackerSample sample;
    std::memset(static_cast<void*>(&sample), kPoison, sizeof sample);
    TrackerSample untouched;
    std::memcpy(static_cast<void*>(&untouched), &sample, sizeof sample);
    const bool delivered = assembler.on_frame(frame, sample);
    const TrackerCounters& after = assembler.counters();
    // Counters only grow (a fuzz input is far too short to wrap them).
    NEEDLE_FUZZ_CHECK(after.samples >= before.samples && after.incomplete >= before.incomplete);
    NEEDLE_FUZZ_CHECK(after.bad_quaternion >= before.bad_quaternion);
    NEEDLE_FUZZ_CHECK(after.timestamp_not_increasing >= before.timestamp_not_increasing);
    NEEDLE_FUZZ_CHECK(after.rejects.sequence_gaps >= before.rejects.sequence_gaps);
    // One frame is rejected at most once, and a delivering frame not at all.
    const std::uint32_t rejected = frame_rejects(after) - frame_rejects(before);
    NEEDLE_FUZZ_CHECK(rejected <= 1);
    if (!delivered) {
      NEEDLE_FUZZ_CHECK(after.samples == before.samples);
      NEEDLE_FUZZ_CHECK(std::memcmp(&sample, &untouched, sizeof sample) == 0);
      return;
    }
    NEEDLE_FUZZ_CHECK(rejected == 0);
    NEEDLE_FUZZ_CHECK(after.samples == before.samples + 1);
    for (double p : sample.position_m)
      NEEDLE_FUZZ_CHECK(finite_within(p, limit::kTrackerPosition_m));
    NEEDLE_FUZZ_CHECK(std::isfinite(sample.fit_rms_m) && sample.fit_rms_m >= 0.0);
    double norm2 = 0.0;
    for (double q : sample.quaternion_wxyz) {
      NEEDLE_FUZZ_CHECK(std::isfinite(q));
      norm2 += q * q;
    }
    if (sample.pose_valid) NEEDLE_FUZZ_CHECK(std::fabs(norm2 - 1.0) <= 1e-9);
    if (have_last) {
      NEEDLE_FUZZ_CHECK(sample.sequence != last_sequence);
      NEEDLE_FUZZ_CHECK(static_cast<std::int32_t>(sample.timestamp_us - last_timestamp_us) > 0);
    }
    have_last = true;
    last_sequence = sample.sequence;
    last_timestamp_us = sample.timestamp_us;
  }
};

// ---- CiA 402 --------------------------------------------------------------------------------
void check_drive(const cia402::DriveStateMachine& drive) {
  NEEDLE_FUZZ_CHECK(cia402::decode_statusword(drive.statusword()) == drive.state());
  const int modes = static_cast<int>(drive.follows_command()) + static_cast<int>(drive.braking()) +
                    static_cast<int>(drive.brake_applied());
  NEEDLE_FUZZ_CHECK(modes == 1);
}

// Master side: the statusword a drive reported and the controlword sent back.
void check_master(std::uint16_t statusword, std::uint8_t side) {
  using cia402::DriveState;
  const DriveState state = cia402::decode_statusword(statusword);
  NEEDLE_FUZZ_CHECK(cia402::to_string(state) != nullptr);
  if (state != DriveState::kUnknown)
    NEEDLE_FUZZ_CHECK(cia402::decode_statusword(cia402::statusword_bits(state)) == state);
  static constexpr DriveState kTargets[4] = {
      DriveState::kOperationEnabled, DriveState::kSwitchOnDisabled, DriveState::kQuickStopActive,
      DriveState::kOperationEnabled};
  const std::uint16_t controlword =
      cia402::controlword_toward(state, kTargets[(side >> 2) & 3u], (side & 2u) != 0);
  NEEDLE_FUZZ_CHECK(cia402::decode_controlword(controlword) != cia402::DeviceCommand::kNone);
}

}  // namespace

int can_frames(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const bool seal = (data[0] & 1u) != 0;
  std::size_t at = 1;
  AssemblerWatch tracker;
  cia402::DriveStateMachine drives[kJoints];
  for (auto& drive : drives) {
    drive.power_on();
    check_drive(drive);
  }
  while (at + 3 <= size) {
    const std::uint32_t id =
        static_cast<std::uint32_t>(data[at]) | (static_cast<std::uint32_t>(data[at + 1]) << 8);
    const std::uint8_t control = data[at + 2];
    at += 3;
    if (id == kResetAssemblerId) {
      tracker.reset();
      continue;
    }
    CanFrame frame;
    frame.id = id;
    frame.length = static_cast<std::uint8_t>(control & 0x0Fu);
    const std::size_t bytes = frame.length < kMaxDataLength ? frame.length : kMaxDataLength;
    if (at + bytes > size) break;
    for (std::size_t i = 0; i < bytes; ++i) frame.data[i] = data[at + i];
    at += bytes;
    const std::uint8_t side = static_cast<std::uint8_t>(control >> 4);
    if (seal && is_protected(classify(frame.id).kind)) e2e::protect(frame);

    NEEDLE_FUZZ_CHECK(to_string(classify(frame.id).kind) != nullptr);
    check_e2e(frame);
    Decoded d;
    const MessageKind kind = decode_all(frame, d);
    tracker.feed(frame);

    switch (kind) {
      case MessageKind::kDriveTorqueCommand:
        drives[joint_of_node(d.torque.node)].apply_controlword(d.torque.controlword);
        break;
      case MessageKind::kDrivePositionCommand:
        drives[joint_of_node(d.position.node)].apply_controlword(d.position.controlword);
        break;
      case MessageKind::kEmergency:
        if (is_drive_node(d.emcy.node)) drives[joint_of_node(d.emcy.node)].raise_fault();
        break;
      case MessageKind::kSync:
        for (auto& drive : drives) drive.step((side & 1u) != 0);
        break;
      case MessageKind::kHeartbeat:
        if (is_drive_node(d.heartbeat.node)) {
          drives[joint_of_node(d.heartbeat.node)].set_warning((side & 1u) != 0);
          drives[joint_of_node(d.heartbeat.node)].set_internal_limit_active((side & 2u) != 0);
        }
        break;
      case MessageKind::kDriveStatusFeedback:
        check_master(d.status.statusword, side);
        break;
      default:
        break;
    }
    for (const auto& drive : drives) check_drive(drive);
  }
  return 0;
}

}  // namespace needle::fuzz
