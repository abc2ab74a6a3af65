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

}  // namespace
}  // namespace needle::can
