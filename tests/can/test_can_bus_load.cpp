// Frame lengths on the wire and the bus load of the needle mapping at 1 Mbit/s.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <random>

#include "firmware/can/bus_layout.hpp"
#include "tests/support/can_bus_load.hpp"

namespace needle::can {
namespace {

TEST(CanBusLoad, FrameLengthFormulasOfTheLiterature) {
  // Davis, Burns, Bril, Lukkien (2007): standard frame with s data bytes takes at most
  // 34 + 8s + 13 + floor((34 + 8s - 1)/4) bit times, i.e. 135 for s = 8 and 111 without stuffing.
  EXPECT_EQ(frame_bits_nominal(8), 111);
  EXPECT_EQ(frame_bits_worst_case(8), 135);
  EXPECT_EQ(frame_bits_nominal(0), 47);
  EXPECT_EQ(frame_bits_worst_case(0), 55);
}

TEST(CanBusLoad, Crc15MatchesCatalogue) {
  // CRC-15/CAN (RevEng catalogue): check("123456789") = 0x059E.
  const char* text = "123456789";
  EXPECT_EQ(can_crc15_bytes(reinterpret_cast<const std::uint8_t*>(text), 9), 0x059E);
}

TEST(CanBusLoad, ExactStuffingOfAnAllZeroFrame) {
  // ID 0, DLC 0: 19 dominant bits and CRC 0 -> 34 zeros, a stuff bit after every fifth: 6.
  CanFrame f;
  EXPECT_EQ(can_crc15(f), 0);
  EXPECT_EQ(frame_bits_exact(f), 34 + 6 + 13);
}

TEST(CanBusLoad, ExactLengthLiesBetweenNominalAndWorstCase) {
  std::mt19937 rng(7);
  for (int i = 0; i < 20000; ++i) {
    CanFrame f;
    f.id = rng() & 0x7FF;
    f.length = static_cast<std::uint8_t>(rng() % 9);
    for (int b = 0; b < f.length; ++b)
      f.data[static_cast<std::size_t>(b)] = static_cast<std::uint8_t>(rng());
    const int bits = frame_bits_exact(f);
    ASSERT_GE(bits, frame_bits_nominal(f.length));
    ASSERT_LE(bits, frame_bits_worst_case(f.length));
  }
}

// The needle mapping: per 5 ms cycle SYNC + 7 x (RPDO1 + TPDO1 + TPDO2); tracker 4 frames at
// 60 Hz; 9 heartbeats (7 drives, tracker, master) every 50 ms.
struct Load {
  double nominal_bit_s;
  double worst_bit_s;
};
Load needle_bus_load() {
  const double cycle_hz = 1.0 / kSamplePeriod_s;
  const int cyclic_lengths[] = {kSyncLength};
  Load load{0, 0};
  auto add = [&](int length, double rate_hz, int count) {
    load.nominal_bit_s += count * rate_hz * frame_bits_nominal(length);
    load.worst_bit_s += count * rate_hz * frame_bits_worst_case(length);
  };
  add(cyclic_lengths[0], cycle_hz, 1);
  add(kDriveTorqueCommandLength, cycle_hz, kJoints);
  add(kDriveMotionFeedbackLength, cycle_hz, kJoints);
  add(kDriveStatusFeedbackLength, cycle_hz, kJoints);
  add(kTrackerFrameLength, 60.0, 4);
  add(kHeartbeatLength, 20.0, 9);
  return load;
}

TEST(CanBusLoad, NeedleMappingFitsOneMegabit) {
  const Load load = needle_bus_load();
  std::printf("needle bus load at 1 Mbit/s: %.1f %% nominal, %.1f %% worst-case stuffing\n",
              load.nominal_bit_s / 1e4, load.worst_bit_s / 1e4);
  RecordProperty("load_nominal_percent", std::to_string(load.nominal_bit_s / 1e4));
  RecordProperty("load_worst_percent", std::to_string(load.worst_bit_s / 1e4));
  // Hand count: cyclic 55 + 7*103 + 14*111 = 2330 bit per 5 ms; tracker 4*111*60; heartbeats
  // 9*55*20.
  EXPECT_NEAR(load.nominal_bit_s, 2330 * 200.0 + 4 * 111 * 60.0 + 9 * 55 * 20.0, 1e-6);
  EXPECT_LT(load.worst_bit_s, 0.65e6);
  // The cyclic exchange of one period, worst case, with a whole tracker sample and all nine
  // heartbeats in the same period, still leaves the controller > 1 ms of the 5 ms.
  const int cycle_bits = frame_bits_worst_case(kSyncLength) +
                         kJoints * (frame_bits_worst_case(kDriveTorqueCommandLength) +
                                    2 * frame_bits_worst_case(kDriveMotionFeedbackLength));
  EXPECT_LT(cycle_bits * 1e-6 + 4 * 135e-6 + 9 * 55e-6, kSamplePeriod_s - 1.0e-3);
}

}  // namespace
}  // namespace needle::can
