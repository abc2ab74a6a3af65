// Every encoder/decoder pair: round trip within half a unit, byte layout against hand-computed
// bytes (little endian, units of bus_layout.hpp), limits, and refusal of non-finite input.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "firmware/can/bus_layout.hpp"
#include "firmware/can/codec.hpp"
#include "firmware/can/e2e.hpp"

namespace needle::can {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(CanCodec, DriveTorqueCommandLayoutAndRoundTrip) {
  DriveTorqueCommand m{2, 0x000F, -1.5, 42};
  CanFrame f;
  ASSERT_EQ(encode(m, f), CodecStatus::kOk);
  EXPECT_EQ(f.id, 0x202u);
  EXPECT_EQ(f.length, 7);
  // controlword 0x000F, torque -1500 (mNm, INTEGER24) = 0xFFFA24, counter 42, CRC.
  EXPECT_EQ(f.data[0], 0x0F);
  EXPECT_EQ(f.data[1], 0x00);
  EXPECT_EQ(f.data[2], 0x24);
  EXPECT_EQ(f.data[3], 0xFA);
  EXPECT_EQ(f.data[4], 0xFF);
  EXPECT_EQ(f.data[5], 42);
  EXPECT_TRUE(e2e::check(f));
  DriveTorqueCommand back;
  ASSERT_EQ(decode(f, back), CodecStatus::kOk);
  EXPECT_EQ(back.node, 2);
  EXPECT_EQ(back.controlword, 0x000F);
  EXPECT_DOUBLE_EQ(back.target_torque_Nm, -1.5);
  EXPECT_EQ(back.sync_counter, 42);
}

TEST(CanCodec, TargetTorqueQuantisationIsHalfAMilliNewtonMetre) {
  for (double torque = -176.0; torque <= 176.0; torque += 0.0137) {
    DriveTorqueCommand m{1, 0x000F, torque, 1};
    CanFrame f;
    ASSERT_EQ(encode(m, f), CodecStatus::kOk);
    DriveTorqueCommand back;
    ASSERT_EQ(decode(f, back), CodecStatus::kOk);
    EXPECT_LE(std::fabs(back.target_torque_Nm - torque), 0.0005 + 1e-12) << torque;
  }
}

TEST(CanCodec, DrivePositionCommandLayoutAndRoundTrip) {
  DrivePositionCommand m{7, 0x001F, 1.000001, 240};
  CanFrame f;
  ASSERT_EQ(encode(m, f), CodecStatus::kOk);
  EXPECT_EQ(f.id, 0x307u);
  EXPECT_EQ(f.length, 8);
  // 1000001 urad = 0x000F4241
  EXPECT_EQ(f.data[2], 0x41);
  EXPECT_EQ(f.data[3], 0x42);
  EXPECT_EQ(f.data[4], 0x0F);
  EXPECT_EQ(f.data[5], 0x00);
  EXPECT_EQ(f.data[6], 240);
  DrivePositionCommand back;
  ASSERT_EQ(decode(f, back), CodecStatus::kOk);
  EXPECT_NEAR(back.target_position_rad, 1.000001, 1e-12);
  EXPECT_EQ(back.controlword, 0x001F);
}

TEST(CanCodec, DriveMotionFeedbackRoundTripAndLimits) {
  const double positions[] = {-limit::kPosition_rad, -1.0, 0.0, 2.9670597, limit::kPosition_rad};
  const double velocities[] = {-limit::kVelocity_rad_s, -3.1415, 0.0004, 0.0006,
                               limit::kVelocity_rad_s};
  for (double q : positions) {
    for (double qd : velocities) {
      DriveMotionFeedback m{5, q, qd, 9};
      CanFrame f;
      ASSERT_EQ(encode(m, f), CodecStatus::kOk);
      EXPECT_EQ(f.id, 0x185u);
      DriveMotionFeedback back;
      ASSERT_EQ(decode(f, back), CodecStatus::kOk);
      EXPECT_LE(std::fabs(back.position_rad - q), 0.5e-6 + 1e-15);
      EXPECT_LE(std::fabs(back.velocity_rad_s - qd), 0.5e-3 + 1e-15);
      EXPECT_EQ(back.sync_counter, 9);
    }
  }
  CanFrame f;
  DriveMotionFeedback bad{5, limit::kPosition_rad + 1e-5, 0.0, 1};
  EXPECT_EQ(encode(bad, f), CodecStatus::kOutOfRange);
  bad = {5, 0.0, limit::kVelocity_rad_s + 0.01, 1};
  EXPECT_EQ(encode(bad, f), CodecStatus::kOutOfRange);
  bad = {5, kNaN, 0.0, 1};
  EXPECT_EQ(encode(bad, f), CodecStatus::kNotFinite);
  bad = {5, 0.0, -kInf, 1};
  EXPECT_EQ(encode(bad, f), CodecStatus::kNotFinite);
  bad = {5, 0.0, 0.0, 0};  // SYNC counters run 1..240
  EXPECT_EQ(encode(bad, f), CodecStatus::kOutOfRange);
  bad = {8, 0.0, 0.0, 1};  // node 8 is no drive
  EXPECT_EQ(encode(bad, f), CodecStatus::kUnknownId);
}

TEST(CanCodec, DriveStatusFeedbackRoundTrip) {
  DriveStatusFeedback m{4, 0x1637, 175.99, 10, 0x01, 200};
  CanFrame f;
  ASSERT_EQ(encode(m, f), CodecStatus::kOk);
  EXPECT_EQ(f.id, 0x284u);
  EXPECT_EQ(f.data[0], 0x37);
  EXPECT_EQ(f.data[1], 0x16);
  EXPECT_EQ(f.data[2], 0xBF);  // 17599 = 0x44BF
  EXPECT_EQ(f.data[3], 0x44);
  EXPECT_EQ(f.data[4], 10);
  DriveStatusFeedback back;
  ASSERT_EQ(decode(f, back), CodecStatus::kOk);
  EXPECT_EQ(back.statusword, 0x1637);
  EXPECT_NEAR(back.torque_Nm, 175.99, 1e-9);
  EXPECT_EQ(back.mode_display, 10);
  EXPECT_EQ(back.error_register, 0x01);
  EXPECT_EQ(back.sync_counter, 200);
}

TEST(CanCodec, TorqueBeyondProtocolRangeRejectedBothWays) {
  CanFrame f;
  DriveTorqueCommand m{1, 0x000F, limit::kTorque_Nm + 0.01, 1};
  EXPECT_EQ(encode(m, f), CodecStatus::kOutOfRange);
  m.target_torque_Nm = kNaN;
  EXPECT_EQ(encode(m, f), CodecStatus::kNotFinite);
  // A frame carrying 300 Nm (representable in INTEGER24) with a valid CRC is still refused.
  f = CanFrame{0x201, 7, {0x0F, 0x00, 0xE0, 0x93, 0x04, 1, 0}};  // 300000 mNm = 0x0493E0
  e2e::protect(f);
  DriveTorqueCommand back{};
  back.target_torque_Nm = 12.0;
  EXPECT_EQ(decode(f, back), CodecStatus::kOutOfRange);
  EXPECT_EQ(back.target_torque_Nm, 12.0) << "a rejected frame must not be written out";
}

TEST(CanCodec, SyncNmtHeartbeatEmergency) {
  CanFrame f;
  ASSERT_EQ(encode(SyncMessage{240}, f), CodecStatus::kOk);
  EXPECT_EQ(f.id, 0x080u);
  EXPECT_EQ(f.length, 1);
  SyncMessage sync;
  ASSERT_EQ(decode(f, sync), CodecStatus::kOk);
  EXPECT_EQ(sync.counter, 240);
  EXPECT_EQ(encode(SyncMessage{0}, f), CodecStatus::kOutOfRange);
  EXPECT_EQ(encode(SyncMessage{241}, f), CodecStatus::kOutOfRange);
  EXPECT_EQ(cia301::next_sync_counter(240), 1);
  EXPECT_EQ(cia301::next_sync_counter(1), 2);

  ASSERT_EQ(encode(NmtMessage{cia301::NmtCommand::kResetCommunication, 0}, f), CodecStatus::kOk);
  EXPECT_EQ(f.id, 0x000u);
  EXPECT_EQ(f.data[0], 0x82);
  EXPECT_EQ(f.data[1], 0x00);
  NmtMessage nmt;
  ASSERT_EQ(decode(f, nmt), CodecStatus::kOk);
  EXPECT_EQ(nmt.command, cia301::NmtCommand::kResetCommunication);
  CanFrame bad_nmt{0x000, 2, {0x03, 0x01}};
  EXPECT_EQ(decode(bad_nmt, nmt), CodecStatus::kUnknownCommand);

  ASSERT_EQ(encode(HeartbeatMessage{0x7F, cia301::NmtState::kOperational}, f), CodecStatus::kOk);
  EXPECT_EQ(f.id, 0x77Fu);
  EXPECT_EQ(f.data[0], 0x05);
  HeartbeatMessage hb;
  ASSERT_EQ(decode(f, hb), CodecStatus::kOk);
  EXPECT_EQ(hb.node, 0x7F);
  CanFrame bad_hb{0x703, 1, {0x06}};
  EXPECT_EQ(decode(bad_hb, hb), CodecStatus::kUnknownCommand);

  EmergencyMessage emcy{3, cia301::emcy::kFollowingError, 0x81, {1, 2, 3, 4, 5}};
  ASSERT_EQ(encode(emcy, f), CodecStatus::kOk);
  EXPECT_EQ(f.id, 0x083u);
  EXPECT_EQ(f.data[0], 0x11);
  EXPECT_EQ(f.data[1], 0x86);
  EXPECT_EQ(f.data[2], 0x81);
  EmergencyMessage back;
  ASSERT_EQ(decode(f, back), CodecStatus::kOk);
  EXPECT_EQ(back.error_code, 0x8611);
  EXPECT_EQ(back.manufacturer[4], 5);
}

TEST(CanCodec, ExpeditedSdoLayoutsOfCia301) {
  CanFrame f;
  // Download 0x6060:00 = 10 (1 byte): command 0x2F.
  SdoRequest req{6, SdoRequest::Kind::kDownload, 0x6060, 0, 1, 10};
  ASSERT_EQ(encode(req, f), CodecStatus::kOk);
  EXPECT_EQ(f.id, 0x606u);
  EXPECT_EQ(f.length, 8);
  const std::uint8_t expected[8] = {0x2F, 0x60, 0x60, 0x00, 0x0A, 0, 0, 0};
  for (int i = 0; i < 8; ++i) EXPECT_EQ(f.data[static_cast<std::size_t>(i)], expected[i]) << i;
  SdoRequest back;
  ASSERT_EQ(decode(f, back), CodecStatus::kOk);
  EXPECT_EQ(back.size, 1);
  EXPECT_EQ(back.value, 10u);
  // 4-byte download: 0x23; 2-byte: 0x2B.
  req = {6, SdoRequest::Kind::kDownload, 0x1016, 1, 4, 0x007F0064};
  ASSERT_EQ(encode(req, f), CodecStatus::kOk);
  EXPECT_EQ(f.data[0], 0x23);
  req = {6, SdoRequest::Kind::kDownload, 0x1017, 0, 2, 50};
  ASSERT_EQ(encode(req, f), CodecStatus::kOk);
  EXPECT_EQ(f.data[0], 0x2B);
  req.value = 0x10000;  // does not fit 2 bytes
  EXPECT_EQ(encode(req, f), CodecStatus::kOutOfRange);

  SdoResponse up{6, SdoResponse::Kind::kUploadData, 0x1000, 0, 4, 0x00020192};
  ASSERT_EQ(encode(up, f), CodecStatus::kOk);
  EXPECT_EQ(f.id, 0x586u);
  EXPECT_EQ(f.data[0], 0x43);
  EXPECT_EQ(f.data[4], 0x92);
  EXPECT_EQ(f.data[5], 0x01);
  EXPECT_EQ(f.data[6], 0x02);
  SdoResponse up_back;
  ASSERT_EQ(decode(f, up_back), CodecStatus::kOk);
  EXPECT_EQ(up_back.value, 0x00020192u);
  SdoResponse abort{6, SdoResponse::Kind::kAbort, 0x2000, 0, 0, cia301::sdo::kAbortNoObject};
  ASSERT_EQ(encode(abort, f), CodecStatus::kOk);
  EXPECT_EQ(f.data[0], 0x80);
  ASSERT_EQ(decode(f, up_back), CodecStatus::kOk);
  EXPECT_EQ(up_back.kind, SdoResponse::Kind::kAbort);
  EXPECT_EQ(up_back.value, 0x06020000u);
  CanFrame segmented{0x606, 8, {0x21, 0x00, 0x10, 0x00, 0x10, 0, 0, 0}};
  EXPECT_EQ(decode(segmented, back), CodecStatus::kUnknownCommand);
}

TEST(CanCodec, TrackerFramesRoundTrip) {
  CanFrame f;
  TrackerHeader h{0xFEDCBA98u, tracker_flags::kPoseValid, 0.00042, 77};
  ASSERT_EQ(encode(h, f), CodecStatus::kOk);
  EXPECT_EQ(f.id, 0x190u);
  TrackerHeader hb;
  ASSERT_EQ(decode(f, hb), CodecStatus::kOk);
  EXPECT_EQ(hb.timestamp_us, 0xFEDCBA98u);
  EXPECT_NEAR(hb.fit_rms_m, 0.00042, 5e-6);
  EXPECT_EQ(hb.sequence, 77);

  TrackerPositionXy xy{-3.999999, 0.1234567, 77};
  ASSERT_EQ(encode(xy, f), CodecStatus::kOk);
  EXPECT_EQ(f.id, 0x290u);
  TrackerPositionXy xyb;
  ASSERT_EQ(decode(f, xyb), CodecStatus::kOk);
  EXPECT_LE(std::fabs(xyb.x_m + 3.999999), 0.5e-6 + 1e-12);
  EXPECT_LE(std::fabs(xyb.y_m - 0.1234567), 0.5e-6 + 1e-12);
  // -1 um as INTEGER24 is FF FF FF.
  xy = {-1e-6, 0.0, 1};
  ASSERT_EQ(encode(xy, f), CodecStatus::kOk);
  EXPECT_EQ(f.data[0], 0xFF);
  EXPECT_EQ(f.data[1], 0xFF);
  EXPECT_EQ(f.data[2], 0xFF);
  EXPECT_EQ(f.data[3], 0x00);

  TrackerPositionZQw zqw{1.5, 1.0, 3};
  ASSERT_EQ(encode(zqw, f), CodecStatus::kOk);
  EXPECT_EQ(f.id, 0x390u);
  TrackerPositionZQw zb;
  ASSERT_EQ(decode(f, zb), CodecStatus::kOk);
  EXPECT_NEAR(zb.qw, 1.0, 1.0 / 32768.0);  // +1 saturates to 32767/32768

  TrackerQuaternionXyz q{-1.0, 0.5, -0.25, 3};
  ASSERT_EQ(encode(q, f), CodecStatus::kOk);
  EXPECT_EQ(f.id, 0x490u);
  EXPECT_EQ(f.data[0], 0x00);  // -32768 = 0x8000
  EXPECT_EQ(f.data[1], 0x80);
  TrackerQuaternionXyz qb;
  ASSERT_EQ(decode(f, qb), CodecStatus::kOk);
  EXPECT_DOUBLE_EQ(qb.qx, -1.0);
  EXPECT_DOUBLE_EQ(qb.qy, 0.5);
  EXPECT_DOUBLE_EQ(qb.qz, -0.25);

  EXPECT_EQ(encode(TrackerPositionXy{4.01, 0.0, 0}, f), CodecStatus::kOutOfRange);
  EXPECT_EQ(encode(TrackerQuaternionXyz{kNaN, 0, 0, 0}, f), CodecStatus::kNotFinite);
  EXPECT_EQ(encode(TrackerHeader{0, 0x80, 0.0, 0}, f), CodecStatus::kReservedBitsSet);
}

}  // namespace
}  // namespace needle::can
