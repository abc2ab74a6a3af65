// hal/dbc/needle_bus.dbc against the codec: the same identifiers and lengths, signals inside
// the frame and not overlapping, the same ranges as bus_layout.hpp, and every encoder's output
// decoded by the DBC to the encoded physical values.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "firmware/can/bus_layout.hpp"
#include "firmware/can/codec.hpp"
#include "tests/hal/dbc_parser.hpp"

#ifndef NEEDLE_DBC_PATH
#error "NEEDLE_DBC_PATH must name hal/dbc/needle_bus.dbc"
#endif

namespace needle::can {
namespace {

const test::DbcFile& dbc() {
  static const test::DbcFile file = test::parse_dbc_file(NEEDLE_DBC_PATH);
  return file;
}

int codec_length(MessageKind kind) {
  switch (kind) {
    case MessageKind::kNmt:
      return kNmtLength;
    case MessageKind::kSync:
      return kSyncLength;
    case MessageKind::kHeartbeat:
      return kHeartbeatLength;
    case MessageKind::kEmergency:
      return kEmergencyLength;
    case MessageKind::kSdoRequest:
    case MessageKind::kSdoResponse:
      return kSdoLength;
    case MessageKind::kDriveTorqueCommand:
      return kDriveTorqueCommandLength;
    case MessageKind::kDrivePositionCommand:
      return kDrivePositionCommandLength;
    case MessageKind::kDriveMotionFeedback:
      return kDriveMotionFeedbackLength;
    case MessageKind::kDriveStatusFeedback:
      return kDriveStatusFeedbackLength;
    default:
      return kTrackerFrameLength;
  }
}

TEST(HalDbc, ParsesWithoutErrors) {
  EXPECT_TRUE(dbc().errors.empty()) << dbc().errors.front();
  EXPECT_EQ(dbc().messages.size(), 67u);
}

TEST(HalDbc, SameIdentifiersAndLengthsAsTheCodec) {
  int known = 0;
  for (std::uint32_t id = 0; id <= 0x7FF; ++id) {
    const MessageKind kind = classify(id).kind;
    const auto it = dbc().messages.find(id);
    if (kind == MessageKind::kUnknown) {
      EXPECT_EQ(it, dbc().messages.end()) << std::hex << id << " in the DBC but not on the bus";
      continue;
    }
    ++known;
    ASSERT_NE(it, dbc().messages.end()) << std::hex << id << " missing from the DBC";
    EXPECT_EQ(it->second.length, codec_length(kind)) << it->second.name;
  }
  EXPECT_EQ(known, static_cast<int>(dbc().messages.size()));
}

TEST(HalDbc, SignalsFitAndDoNotOverlap) {
  for (const auto& [id, message] : dbc().messages) {
    std::uint64_t used = 0;
    for (const test::DbcSignal& s : message.signals) {
      EXPECT_TRUE(s.little_endian) << message.name << "." << s.name;
      EXPECT_LE(s.start_bit + s.length, 8 * message.length) << message.name << "." << s.name;
      const std::uint64_t bits = (s.length >= 64 ? ~0ULL : ((1ULL << s.length) - 1)) << s.start_bit;
      EXPECT_EQ(used & bits, 0u) << message.name << "." << s.name << " overlaps";
      used |= bits;
    }
  }
}

TEST(HalDbc, RangesMatchTheProtocolLimits) {
  const test::DbcMessage& motion = dbc().messages.at(0x183);
  EXPECT_DOUBLE_EQ(motion.signal("Position")->maximum, limit::kPosition_rad);
  EXPECT_DOUBLE_EQ(motion.signal("Position")->factor, scale::kPosition_rad);
  EXPECT_DOUBLE_EQ(motion.signal("Velocity")->maximum, limit::kVelocity_rad_s);
  EXPECT_DOUBLE_EQ(motion.signal("Velocity")->factor, scale::kVelocity_rad_s);
  const test::DbcMessage& torque = dbc().messages.at(0x203);
  EXPECT_DOUBLE_EQ(torque.signal("TargetTorque")->maximum, limit::kTorque_Nm);
  EXPECT_DOUBLE_EQ(torque.signal("TargetTorque")->factor, scale::kTargetTorque_Nm);
  EXPECT_DOUBLE_EQ(dbc().messages.at(0x283).signal("Torque")->factor, scale::kTorque_Nm);
  EXPECT_DOUBLE_EQ(dbc().messages.at(0x290).signal("X")->factor, scale::kTrackerPosition_m);
  EXPECT_DOUBLE_EQ(dbc().messages.at(0x490).signal("Qx")->factor, scale::kQuaternion);
}

std::map<std::string, double> decoded(const CanFrame& f) {
  auto values = test::dbc_decode(dbc(), f);
  EXPECT_TRUE(values.has_value()) << std::hex << f.id;
  return values.value_or(std::map<std::string, double>{});
}

TEST(HalDbc, DecodesEveryEncoderOutput) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 500; ++trial) {
    const std::uint8_t node = static_cast<std::uint8_t>(1 + trial % 7);
    const std::uint8_t counter = static_cast<std::uint8_t>(1 + trial % 240);
    CanFrame f;

    DriveTorqueCommand tc{node, static_cast<std::uint16_t>(rng()), 176.0 * unit(rng), counter};
    ASSERT_EQ(encode(tc, f), CodecStatus::kOk);
    auto v = decoded(f);
    EXPECT_NEAR(v["TargetTorque"], tc.target_torque_Nm, 0.0005 + 1e-9);
    EXPECT_EQ(v["Controlword"], tc.controlword);
    EXPECT_EQ(v["SyncCounter"], counter);
    EXPECT_EQ(v["Crc"], f.data[6]);

    DrivePositionCommand pc{node, 0x000F, 3.0 * unit(rng), counter};
    ASSERT_EQ(encode(pc, f), CodecStatus::kOk);
    v = decoded(f);
    EXPECT_NEAR(v["TargetPosition"], pc.target_position_rad, 0.5e-6 + 1e-12);

    DriveMotionFeedback mf{node, 3.1 * unit(rng), 9.0 * unit(rng), counter};
    ASSERT_EQ(encode(mf, f), CodecStatus::kOk);
    v = decoded(f);
    EXPECT_NEAR(v["Position"], mf.position_rad, 0.5e-6 + 1e-12);
    EXPECT_NEAR(v["Velocity"], mf.velocity_rad_s, 0.5e-3 + 1e-12);
    EXPECT_EQ(v["SyncCounter"], counter);

    DriveStatusFeedback sf{node,   static_cast<std::uint16_t>(rng()), 200.0 * unit(rng), -1, 0x81,
                           counter};
    ASSERT_EQ(encode(sf, f), CodecStatus::kOk);
    v = decoded(f);
    EXPECT_EQ(v["Statusword"], sf.statusword);
    EXPECT_NEAR(v["Torque"], sf.torque_Nm, 0.005 + 1e-9);
    EXPECT_EQ(v["ModeDisplay"], -1);
    EXPECT_EQ(v["ErrorRegister"], 0x81);

    const std::uint8_t seq = static_cast<std::uint8_t>(rng());
    TrackerHeader th{static_cast<std::uint32_t>(rng()), static_cast<std::uint8_t>(rng() & 3),
                     0.002 * (unit(rng) + 1) / 2, seq};
    ASSERT_EQ(encode(th, f), CodecStatus::kOk);
    v = decoded(f);
    EXPECT_EQ(v["Timestamp"], th.timestamp_us);
    EXPECT_EQ(v["PoseValid"], th.flags & 1);
    EXPECT_EQ(v["PartlyOccluded"], (th.flags >> 1) & 1);
    EXPECT_NEAR(v["FitRms"], th.fit_rms_m, 5e-6 + 1e-12);
    EXPECT_EQ(v["Sequence"], seq);

    TrackerPositionXy xy{3.9 * unit(rng), 3.9 * unit(rng), seq};
    ASSERT_EQ(encode(xy, f), CodecStatus::kOk);
    v = decoded(f);
    EXPECT_NEAR(v["X"], xy.x_m, 0.5e-6 + 1e-12);
    EXPECT_NEAR(v["Y"], xy.y_m, 0.5e-6 + 1e-12);

    TrackerPositionZQw zqw{3.9 * unit(rng), unit(rng), seq};
    ASSERT_EQ(encode(zqw, f), CodecStatus::kOk);
    v = decoded(f);
    EXPECT_NEAR(v["Z"], zqw.z_m, 0.5e-6 + 1e-12);
    EXPECT_NEAR(v["Qw"], zqw.qw, 1.0 / 32768.0);

    TrackerQuaternionXyz q{unit(rng), unit(rng), unit(rng), seq};
    ASSERT_EQ(encode(q, f), CodecStatus::kOk);
    v = decoded(f);
    EXPECT_NEAR(v["Qx"], q.qx, 1.0 / 32768.0);
    EXPECT_NEAR(v["Qy"], q.qy, 1.0 / 32768.0);
    EXPECT_NEAR(v["Qz"], q.qz, 1.0 / 32768.0);
  }
  CanFrame f;
  ASSERT_EQ(encode(SdoRequest{5, SdoRequest::Kind::kDownload, 0x1017, 0, 2, 50}, f),
            CodecStatus::kOk);
  auto v = decoded(f);
  EXPECT_EQ(v["Command"], 0x2B);
  EXPECT_EQ(v["Index"], 0x1017);
  EXPECT_EQ(v["Data"], 50);
  ASSERT_EQ(encode(EmergencyMessage{16, 0x8130, 0x11, {7, 0, 0, 0, 0}}, f), CodecStatus::kOk);
  v = decoded(f);
  EXPECT_EQ(v["ErrorCode"], 0x8130);
  EXPECT_EQ(v["Manufacturer"], 7);
  ASSERT_EQ(encode(SyncMessage{77}, f), CodecStatus::kOk);
  EXPECT_EQ(decoded(f)["Counter"], 77);
  ASSERT_EQ(encode(HeartbeatMessage{16, cia301::NmtState::kPreOperational}, f), CodecStatus::kOk);
  EXPECT_EQ(decoded(f)["NmtState"], 127);
}

TEST(HalDbc, CandumpLineParser) {
  double t = 0;
  std::string iface;
  CanFrame f;
  ASSERT_TRUE(
      test::parse_candump_line("(1700000000.123456) vcan0 283#3716BF440A01C8AA", t, iface, f));
  EXPECT_EQ(iface, "vcan0");
  EXPECT_EQ(f.id, 0x283u);
  EXPECT_EQ(f.length, 8);
  EXPECT_EQ(f.data[7], 0xAA);
  ASSERT_TRUE(test::parse_candump_line("(1.000000) vcan0 080#05", t, iface, f));
  EXPECT_EQ(f.length, 1);
  EXPECT_FALSE(test::parse_candump_line("(1.0) vcan0 12345678#00", t, iface, f));
}

}  // namespace
}  // namespace needle::can
