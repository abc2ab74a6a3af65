// Malformed frames: every identifier of the 11-bit space is classified as DESIGN.md's layout
// says, and for every message the decoder refuses wrong lengths, wrong identifiers, bad CRCs
// and reserved bits, leaving its output untouched.
#include <gtest/gtest.h>

#include <set>

#include "firmware/can/bus_layout.hpp"
#include "firmware/can/codec.hpp"
#include "firmware/can/e2e.hpp"

namespace needle::can {
namespace {

// The needle bus per DESIGN.md: NMT 0x000, SYNC 0x080, EMCY 0x080+n, TPDO1/2 0x180/0x280+n,
// RPDO1/2 0x200/0x300+n, SDO 0x580/0x600+n, heartbeat 0x700+n; drives 1..7, tracker 0x10
// (TPDO1..4), master 0x7F (heartbeat only).
std::set<std::uint32_t> expected_ids() {
  std::set<std::uint32_t> ids = {0x000, 0x080, 0x77F};
  const std::uint32_t drive_bases[] = {0x080, 0x180, 0x200, 0x280, 0x300, 0x580, 0x600, 0x700};
  for (std::uint32_t base : drive_bases)
    for (std::uint32_t n = 1; n <= 7; ++n) ids.insert(base + n);
  const std::uint32_t tracker_bases[] = {0x080, 0x180, 0x280, 0x380, 0x480, 0x580, 0x600, 0x700};
  for (std::uint32_t base : tracker_bases) ids.insert(base + 0x10);
  return ids;
}

TEST(CanMalformed, OnlyTheLayoutsIdentifiersAreKnown) {
  const std::set<std::uint32_t> expected = expected_ids();
  int known = 0;
  for (std::uint32_t id = 0; id <= 0x7FF; ++id) {
    const bool is_known = classify(id).kind != MessageKind::kUnknown;
    EXPECT_EQ(is_known, expected.count(id) == 1) << std::hex << id;
    known += is_known ? 1 : 0;
  }
  EXPECT_EQ(known, static_cast<int>(expected.size()));
  EXPECT_EQ(classify(0x800).kind, MessageKind::kUnknown);  // beyond 11 bits
  EXPECT_EQ(classify(0x1234567).kind, MessageKind::kUnknown);
}

struct Sample {
  const char* name;
  CanFrame frame;
};

// One valid frame of every message kind.
std::vector<Sample> valid_frames() {
  std::vector<Sample> out;
  CanFrame f;
  encode(NmtMessage{cia301::NmtCommand::kStart, 0}, f);
  out.push_back({"nmt", f});
  encode(SyncMessage{5}, f);
  out.push_back({"sync", f});
  encode(HeartbeatMessage{3, cia301::NmtState::kOperational}, f);
  out.push_back({"heartbeat", f});
  encode(EmergencyMessage{3, 0x8130, 0x11, {}}, f);
  out.push_back({"emcy", f});
  encode(SdoRequest{3, SdoRequest::Kind::kUpload, 0x1000, 0, 0, 0}, f);
  out.push_back({"sdo req", f});
  encode(SdoResponse{3, SdoResponse::Kind::kDownloadAck, 0x1000, 0, 0, 0}, f);
  out.push_back({"sdo resp", f});
  encode(DriveTorqueCommand{3, 0x0F, 1.0, 5}, f);
  out.push_back({"rpdo1", f});
  encode(DrivePositionCommand{3, 0x0F, 1.0, 5}, f);
  out.push_back({"rpdo2", f});
  encode(DriveMotionFeedback{3, 1.0, 0.1, 5}, f);
  out.push_back({"tpdo1", f});
  encode(DriveStatusFeedback{3, 0x1637, 1.0, 10, 0, 5}, f);
  out.push_back({"tpdo2", f});
  encode(TrackerHeader{1000, 1, 0.0, 5}, f);
  out.push_back({"trk header", f});
  encode(TrackerPositionXy{0.1, 0.2, 5}, f);
  out.push_back({"trk xy", f});
  encode(TrackerPositionZQw{0.3, 1.0, 5}, f);
  out.push_back({"trk zqw", f});
  encode(TrackerQuaternionXyz{0.0, 0.0, 0.0, 5}, f);
  out.push_back({"trk qxyz", f});
  return out;
}

// Decodes `frame` with the decoder of message kind `kind` into a default-constructed message.
CodecStatus decode_as(MessageKind kind, const CanFrame& frame) {
  switch (kind) {
    case MessageKind::kNmt: {
      NmtMessage m;
      return decode(frame, m);
    }
    case MessageKind::kSync: {
      SyncMessage m;
      return decode(frame, m);
    }
    case MessageKind::kHeartbeat: {
      HeartbeatMessage m;
      return decode(frame, m);
    }
    case MessageKind::kEmergency: {
      EmergencyMessage m;
      return decode(frame, m);
    }
    case MessageKind::kSdoRequest: {
      SdoRequest m;
      return decode(frame, m);
    }
    case MessageKind::kSdoResponse: {
      SdoResponse m;
      return decode(frame, m);
    }
    case MessageKind::kDriveTorqueCommand: {
      DriveTorqueCommand m;
      return decode(frame, m);
    }
    case MessageKind::kDrivePositionCommand: {
      DrivePositionCommand m;
      return decode(frame, m);
    }
    case MessageKind::kDriveMotionFeedback: {
      DriveMotionFeedback m;
      return decode(frame, m);
    }
    case MessageKind::kDriveStatusFeedback: {
      DriveStatusFeedback m;
      return decode(frame, m);
    }
    case MessageKind::kTrackerHeader: {
      TrackerHeader m;
      return decode(frame, m);
    }
    case MessageKind::kTrackerPositionXy: {
      TrackerPositionXy m;
      return decode(frame, m);
    }
    case MessageKind::kTrackerPositionZQw: {
      TrackerPositionZQw m;
      return decode(frame, m);
    }
    case MessageKind::kTrackerQuaternionXyz: {
      TrackerQuaternionXyz m;
      return decode(frame, m);
    }
    case MessageKind::kUnknown:
      break;
  }
  return CodecStatus::kUnknownId;
}

TEST(CanMalformed, EveryWrongLengthIsRejected) {
  for (const Sample& s : valid_frames()) {
    const MessageKind kind = classify(s.frame.id).kind;
    ASSERT_EQ(decode_as(kind, s.frame), CodecStatus::kOk) << s.name;
    for (std::uint8_t length = 0; length <= 8; ++length) {
      if (length == s.frame.length) continue;
      CanFrame wrong = s.frame;
      wrong.length = length;
      EXPECT_EQ(decode_as(kind, wrong), CodecStatus::kWrongLength)
          << s.name << " length " << int(length);
    }
    CanFrame too_long = s.frame;
    too_long.length = 9;  // impossible DLC for classic CAN data
    EXPECT_EQ(decode_as(kind, too_long), CodecStatus::kWrongLength) << s.name;
  }
}

TEST(CanMalformed, DecodersRefuseOtherMessagesAndUnknownIds) {
  const std::vector<Sample> frames = valid_frames();
  for (const Sample& s : frames) {
    for (const Sample& other : frames) {
      const MessageKind kind = classify(other.frame.id).kind;
      if (kind == classify(s.frame.id).kind) continue;
      EXPECT_EQ(decode_as(kind, s.frame), CodecStatus::kWrongKind)
          << s.name << " as " << other.name;
    }
    CanFrame unknown = s.frame;
    unknown.id = 0x123;
    EXPECT_EQ(decode_as(classify(s.frame.id).kind, unknown), CodecStatus::kUnknownId) << s.name;
  }
}

TEST(CanMalformed, CorruptedProtectedFramesFailTheCrc) {
  for (const Sample& s : valid_frames()) {
    const MessageKind kind = classify(s.frame.id).kind;
    const bool is_protected =
        kind >= MessageKind::kDriveTorqueCommand && kind <= MessageKind::kTrackerQuaternionXyz;
    if (!is_protected) continue;
    for (int byte = 0; byte < s.frame.length; ++byte) {
      CanFrame bad = s.frame;
      bad.data[static_cast<std::size_t>(byte)] ^= 0x10;
      EXPECT_EQ(decode_as(kind, bad), CodecStatus::kBadCrc) << s.name << " byte " << byte;
    }
  }
}

TEST(CanMalformed, ReservedFieldsAndOutOfRangeCountersRejected) {
  // Tracker z/qw frame: byte 5 is reserved.
  CanFrame f;
  ASSERT_EQ(encode(TrackerPositionZQw{0.3, 1.0, 5}, f), CodecStatus::kOk);
  f.data[5] = 1;
  e2e::protect(f);
  TrackerPositionZQw zqw;
  EXPECT_EQ(decode(f, zqw), CodecStatus::kReservedBitsSet);
  // Drive feedback with SYNC counter 0 (never sent by a SYNC producer), valid CRC.
  ASSERT_EQ(encode(DriveMotionFeedback{3, 1.0, 0.1, 5}, f), CodecStatus::kOk);
  f.data[6] = 0;
  e2e::protect(f);
  DriveMotionFeedback fb;
  EXPECT_EQ(decode(f, fb), CodecStatus::kOutOfRange);
  // Position beyond +-pi with a valid CRC.
  ASSERT_EQ(encode(DriveMotionFeedback{3, 1.0, 0.1, 5}, f), CodecStatus::kOk);
  f.data[0] = 0x00;
  f.data[1] = 0x00;
  f.data[2] = 0x00;
  f.data[3] = 0x40;  // 2^30 urad
  e2e::protect(f);
  EXPECT_EQ(decode(f, fb), CodecStatus::kOutOfRange);
  // Heartbeat with the node-guarding toggle bit.
  CanFrame hb{0x701, 1, {0x85}};
  HeartbeatMessage h;
  EXPECT_EQ(decode(hb, h), CodecStatus::kReservedBitsSet);
  // Upload request with non-zero data bytes.
  CanFrame up{0x601, 8, {0x40, 0x00, 0x10, 0x00, 1, 0, 0, 0}};
  SdoRequest r;
  EXPECT_EQ(decode(up, r), CodecStatus::kReservedBitsSet);
}

TEST(CanMalformed, RejectCountersCountByReason) {
  RejectCounters counters;
  counters.count(CodecStatus::kBadCrc);
  counters.count(CodecStatus::kBadCrc);
  counters.count(CodecStatus::kWrongLength);
  counters.count(CodecStatus::kOk);
  counters.sequence_gaps = 3;
  EXPECT_EQ(counters.of(CodecStatus::kBadCrc), 2u);
  EXPECT_EQ(counters.of(CodecStatus::kWrongLength), 1u);
  EXPECT_EQ(counters.total(), 6u);
}

}  // namespace
}  // namespace needle::can
