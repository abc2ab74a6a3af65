// The codec, E2E and tracker reassembly run without any heap allocation (firmware rule).
#include <gtest/gtest.h>

#include "firmware/can/cia402_drive.hpp"
#include "firmware/can/codec.hpp"
#include "firmware/can/tracker_assembler.hpp"
#include "tests/support/alloc_counter.hpp"

namespace needle::can {
namespace {

TEST(CanAlloc, HotPathsAllocateNothing) {
  TrackerAssembler assembler;
  cia402::DriveStateMachine machine;
  machine.power_on();
  int decoded = 0;
  test::AllocationGuard guard;
  for (int k = 0; k < 1000; ++k) {
    const std::uint8_t counter = static_cast<std::uint8_t>(1 + k % 240);
    CanFrame f;
    DriveTorqueCommand command;
    if (encode(DriveTorqueCommand{3, 0x000F, 0.001 * k, counter}, f) == CodecStatus::kOk &&
        decode(f, command) == CodecStatus::kOk) {
      ++decoded;
    }
    DriveMotionFeedback motion;
    if (encode(DriveMotionFeedback{3, 1e-4 * k, 0.1, counter}, f) == CodecStatus::kOk &&
        decode(f, motion) == CodecStatus::kOk) {
      ++decoded;
    }
    machine.apply_controlword(command.controlword);
    const std::uint8_t seq = static_cast<std::uint8_t>(k);
    TrackerSample sample;
    CanFrame parts[4];
    encode(TrackerHeader{static_cast<std::uint32_t>(1000 + 16667 * k), 1, 0.0, seq}, parts[0]);
    encode(TrackerPositionXy{0.1, 0.2, seq}, parts[1]);
    encode(TrackerPositionZQw{0.3, 1.0, seq}, parts[2]);
    encode(TrackerQuaternionXyz{0.0, 0.0, 0.0, seq}, parts[3]);
    for (const CanFrame& p : parts) decoded += assembler.on_frame(p, sample) ? 1 : 0;
  }
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_EQ(decoded, 3000);
}

}  // namespace
}  // namespace needle::can
