// E2E protection: CRC-8/AUTOSAR against the published check value, and detection of the
// corruptions E2E exists for (any single/double bit flip, a frame on the wrong identifier).
#include <gtest/gtest.h>

#include <cstring>

#include "firmware/can/codec.hpp"
#include "firmware/can/e2e.hpp"

namespace needle::can {
namespace {

TEST(CanE2e, Crc8H2fMatchesCatalogueCheckValue) {
  // CRC-8/AUTOSAR in the CRC RevEng catalogue: check("123456789") = 0xDF.
  const char* text = "123456789";
  EXPECT_EQ(e2e::crc8_h2f(reinterpret_cast<const std::uint8_t*>(text), std::strlen(text)), 0xDF);
  // AUTOSAR SWS CRC Library example: 00 00 00 00 -> 0x12.
  const std::uint8_t zeros[4] = {0, 0, 0, 0};
  EXPECT_EQ(e2e::crc8_h2f(zeros, 4), 0x12);
  const std::uint8_t a[3] = {0xF2, 0x01, 0x83};
  EXPECT_EQ(e2e::crc8_h2f(a, 3), 0xC2);
  const std::uint8_t b[4] = {0x0F, 0xAA, 0x00, 0x55};
  EXPECT_EQ(e2e::crc8_h2f(b, 4), 0xC6);
  const std::uint8_t c[4] = {0xFF, 0xFF, 0xFF, 0xFF};
  EXPECT_EQ(e2e::crc8_h2f(c, 4), 0x6C);
  const std::uint8_t d[9] = {0x33, 0x22, 0x55, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE, 0xFF};
  EXPECT_EQ(e2e::crc8_h2f(d, 9), 0x11);
}

CanFrame protected_frame() {
  DriveMotionFeedback m;
  m.node = 3;
  m.position_rad = 0.123456;
  m.velocity_rad_s = -0.5;
  m.sync_counter = 17;
  CanFrame f;
  EXPECT_EQ(encode(m, f), CodecStatus::kOk);
  return f;
}

TEST(CanE2e, EverySingleAndDoubleBitFlipIsDetected) {
  const CanFrame good = protected_frame();
  ASSERT_TRUE(e2e::check(good));
  const int bits = good.length * 8;
  for (int a = 0; a < bits; ++a) {
    CanFrame one = good;
    one.data[static_cast<std::size_t>(a / 8)] ^= static_cast<std::uint8_t>(1u << (a % 8));
    EXPECT_FALSE(e2e::check(one)) << "bit " << a;
    for (int b = a + 1; b < bits; ++b) {
      CanFrame two = one;
      two.data[static_cast<std::size_t>(b / 8)] ^= static_cast<std::uint8_t>(1u << (b % 8));
      EXPECT_FALSE(e2e::check(two)) << "bits " << a << ", " << b;
    }
  }
}

TEST(CanE2e, FrameMovedToAnotherIdentifierFails) {
  CanFrame moved = protected_frame();
  moved.id = 0x184;  // same layout, drive 4 instead of 3
  EXPECT_FALSE(e2e::check(moved));
  DriveMotionFeedback m;
  EXPECT_EQ(decode(moved, m), CodecStatus::kBadCrc);
}

// The commands' CRC starts with the master's session identity: the oracle is crc8_h2f over the
// identity (LE), the COB-ID (LE) and the data bytes, laid out by hand.
TEST(CanE2e, CommandCrcIsKeyedByTheSessionIdentity) {
  const std::uint32_t identity = 0x5EED1234u;
  CanFrame f;
  ASSERT_EQ(encode(DriveTorqueCommand{3, 0x000F, 1.25, 17}, f, identity), CodecStatus::kOk);
  std::uint8_t bytes[4 + 2 + 6] = {0x34,
                                   0x12,
                                   0xED,
                                   0x5E,
                                   static_cast<std::uint8_t>(f.id & 0xFF),
                                   static_cast<std::uint8_t>(f.id >> 8)};
  std::memcpy(bytes + 6, f.data.data(), 6);
  EXPECT_EQ(f.data[6], e2e::crc8_h2f(bytes, sizeof bytes));
  DriveTorqueCommand m;
  EXPECT_EQ(decode(f, m, identity), CodecStatus::kOk);
  EXPECT_EQ(decode(f, m), CodecStatus::kBadCrc) << "the plain CRC (a sender without the identity)";
  // Every identity of another seed fails, on every frame (the CRC is affine in its start
  // register); one of the same seed passes: the 8-bit limit PROTOCOL.md states.
  int other_seed_passed = 0, same_seed_failed = 0, same_seed_seen = 0;
  for (std::uint32_t other = 1; other < 20000; ++other) {
    const bool same = e2e::identity_seed(other) == e2e::identity_seed(identity);
    const bool ok = decode(f, m, other) == CodecStatus::kOk;
    same_seed_seen += same ? 1 : 0;
    other_seed_passed += !same && ok ? 1 : 0;
    same_seed_failed += same && !ok ? 1 : 0;
  }
  EXPECT_EQ(other_seed_passed, 0);
  EXPECT_EQ(same_seed_failed, 0);
  EXPECT_GT(same_seed_seen, 40);  // ~20000 / 256
  // Feedback is not keyed: the identity changes nothing.
  CanFrame fb, fb_keyed;
  ASSERT_EQ(encode(DriveMotionFeedback{3, 0.5, 0.1, 17}, fb), CodecStatus::kOk);
  ASSERT_EQ(encode(DrivePositionCommand{3, 0x000F, 0.5, 17}, fb_keyed, identity), CodecStatus::kOk);
  DriveMotionFeedback back;
  EXPECT_EQ(decode(fb, back), CodecStatus::kOk);
  DrivePositionCommand pc;
  EXPECT_EQ(decode(fb_keyed, pc, identity), CodecStatus::kOk);
  EXPECT_EQ(decode(fb_keyed, pc), CodecStatus::kBadCrc);
}

}  // namespace
}  // namespace needle::can
