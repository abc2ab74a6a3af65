// Tracker samples over four frames: assembly in any order, loss of a frame, sequence gaps,
// duplicates, non-unit quaternions and time stamps that do not advance are counted and refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "firmware/can/codec.hpp"
#include "firmware/can/tracker_assembler.hpp"

namespace needle::can {
namespace {

std::vector<CanFrame> sample_frames(std::uint8_t seq, std::uint32_t t_us, double x,
                                    double angle_rad,
                                    std::uint8_t flags = tracker_flags::kPoseValid) {
  // Rotation by angle about the unit axis (1,2,2)/3.
  const double s = std::sin(angle_rad / 2), c = std::cos(angle_rad / 2);
  std::vector<CanFrame> out(4);
  EXPECT_EQ(encode(TrackerHeader{t_us, flags, 0.0002, seq}, out[0]), CodecStatus::kOk);
  EXPECT_EQ(encode(TrackerPositionXy{x, -0.25, seq}, out[1]), CodecStatus::kOk);
  EXPECT_EQ(encode(TrackerPositionZQw{1.1, c, seq}, out[2]), CodecStatus::kOk);
  EXPECT_EQ(encode(TrackerQuaternionXyz{s / 3, 2 * s / 3, 2 * s / 3, seq}, out[3]),
            CodecStatus::kOk);
  return out;
}

int feed(TrackerAssembler& a, const std::vector<CanFrame>& frames, TrackerSample& last) {
  int completed = 0;
  for (const CanFrame& f : frames) completed += a.on_frame(f, last) ? 1 : 0;
  return completed;
}

TEST(CanTrackerAssembler, CompleteSampleInAnyOrder) {
  std::vector<CanFrame> frames = sample_frames(10, 1000000, 0.1234, 0.3);
  std::sort(frames.begin(), frames.end(),
            [](const CanFrame& a, const CanFrame& b) { return a.id > b.id; });
  TrackerAssembler a;
  TrackerSample s;
  ASSERT_EQ(feed(a, frames, s), 1);
  EXPECT_EQ(s.sequence, 10);
  EXPECT_EQ(s.timestamp_us, 1000000u);
  EXPECT_TRUE(s.pose_valid);
  EXPECT_NEAR(s.position_m[0], 0.1234, 0.5e-6);
  EXPECT_NEAR(s.position_m[1], -0.25, 0.5e-6);
  EXPECT_NEAR(s.position_m[2], 1.1, 0.5e-6);
  // Rotation angle survives quantisation to well below the 0.1 deg budget.
  const double angle = 2 * std::acos(std::min(1.0, s.quaternion_wxyz[0]));
  EXPECT_NEAR(angle, 0.3, 1e-4);
  double norm2 = 0;
  for (double c : s.quaternion_wxyz) norm2 += c * c;
  EXPECT_NEAR(norm2, 1.0, 1e-12);
  EXPECT_EQ(a.counters().samples, 1u);
}

TEST(CanTrackerAssembler, LostFrameAbandonsTheSampleOnly) {
  TrackerAssembler a;
  TrackerSample s;
  std::vector<CanFrame> first = sample_frames(1, 1000, 0.0, 0.1);
  first.erase(first.begin() + 2);  // z/qw lost
  EXPECT_EQ(feed(a, first, s), 0);
  EXPECT_EQ(feed(a, sample_frames(2, 17667, 0.0, 0.1), s), 1);
  EXPECT_EQ(a.counters().incomplete, 1u);
  EXPECT_EQ(s.sequence, 2);
}

TEST(CanTrackerAssembler, SequenceGapsAreCountedAcrossWrap) {
  TrackerAssembler a;
  TrackerSample s;
  EXPECT_EQ(feed(a, sample_frames(254, 1000, 0.0, 0.1), s), 1);
  EXPECT_EQ(feed(a, sample_frames(255, 2000, 0.0, 0.1), s), 1);
  EXPECT_EQ(feed(a, sample_frames(0, 3000, 0.0, 0.1), s), 1);  // wrap, no gap
  EXPECT_EQ(a.counters().rejects.sequence_gaps, 0u);
  EXPECT_EQ(feed(a, sample_frames(4, 7000, 0.0, 0.1), s), 1);  // 1, 2, 3 missing
  EXPECT_EQ(a.counters().rejects.sequence_gaps, 3u);
}

TEST(CanTrackerAssembler, DuplicatesAreRefused) {
  TrackerAssembler a;
  TrackerSample s;
  const std::vector<CanFrame> frames = sample_frames(7, 5000, 0.0, 0.1);
  EXPECT_FALSE(a.on_frame(frames[0], s));
  EXPECT_FALSE(a.on_frame(frames[0], s));  // duplicate inside the sample
  EXPECT_EQ(feed(a, {frames[1], frames[2], frames[3]}, s), 1);
  EXPECT_EQ(feed(a, frames, s), 0);  // the whole sample replayed
  EXPECT_EQ(a.counters().rejects.stale, 5u);
  EXPECT_EQ(a.counters().rejects.conflicting, 0u) << "identical repeats are no second sender";
  EXPECT_EQ(a.counters().samples, 1u);
}

TEST(CanTrackerAssembler, SameSequenceOtherContentIsConflicting) {
  // A second sender on the tracker's identifiers: its frames repeat a sequence number already
  // taken (in the sample being assembled, or of the last delivered one) with other content.
  TrackerAssembler a;
  TrackerSample s;
  const std::vector<CanFrame> real = sample_frames(7, 5000, 0.0, 0.1);
  const std::vector<CanFrame> rogue =
      sample_frames(7, 5000, 0.005, 0.1);  // 5 mm away, same sequence
  EXPECT_FALSE(a.on_frame(real[1], s));
  EXPECT_FALSE(a.on_frame(rogue[1], s));  // inside the sample being assembled
  EXPECT_EQ(a.counters().rejects.conflicting, 1u);
  EXPECT_EQ(feed(a, {real[0], real[2], real[3]}, s), 1);
  EXPECT_DOUBLE_EQ(s.position_m[0], 0.0) << "the first (real) frame was kept";
  EXPECT_EQ(feed(a, rogue, s), 0);  // after delivery: the header, z and q are identical, x differs
  EXPECT_EQ(a.counters().rejects.conflicting, 2u);
  EXPECT_EQ(a.counters().rejects.stale, 3u);
  EXPECT_EQ(a.counters().samples, 1u);
}

TEST(CanTrackerAssembler, NonUnitQuaternionRefused) {
  TrackerAssembler a;
  TrackerSample s;
  std::vector<CanFrame> frames = sample_frames(1, 1000, 0.0, 0.1);
  EXPECT_EQ(encode(TrackerPositionZQw{1.1, 0.9, 1}, frames[2]), CodecStatus::kOk);  // |q| ~ 0.9
  EXPECT_EQ(feed(a, frames, s), 0);
  EXPECT_EQ(a.counters().bad_quaternion, 1u);
}

TEST(CanTrackerAssembler, InvalidPoseIsDeliveredAsInvalid) {
  TrackerAssembler a;
  TrackerSample s;
  std::vector<CanFrame> frames(4);
  ASSERT_EQ(encode(TrackerHeader{1000, 0, 0.0, 3}, frames[0]), CodecStatus::kOk);
  ASSERT_EQ(encode(TrackerPositionXy{0, 0, 3}, frames[1]), CodecStatus::kOk);
  ASSERT_EQ(encode(TrackerPositionZQw{0, 0, 3}, frames[2]), CodecStatus::kOk);
  ASSERT_EQ(encode(TrackerQuaternionXyz{0, 0, 0, 3}, frames[3]), CodecStatus::kOk);
  ASSERT_EQ(feed(a, frames, s), 1);
  EXPECT_FALSE(s.pose_valid);
}

TEST(CanTrackerAssembler, TimestampMustAdvanceAcrossWrap) {
  TrackerAssembler a;
  TrackerSample s;
  EXPECT_EQ(feed(a, sample_frames(1, 0xFFFFF000u, 0.0, 0.1), s), 1);
  EXPECT_EQ(feed(a, sample_frames(2, 0x00000100u, 0.0, 0.1), s), 1);  // wrapped, advanced 4352 us
  EXPECT_EQ(feed(a, sample_frames(3, 0x00000100u, 0.0, 0.1), s), 0);  // did not advance
  EXPECT_EQ(a.counters().timestamp_not_increasing, 1u);
}

TEST(CanTrackerAssembler, ForeignAndCorruptFramesCounted) {
  TrackerAssembler a;
  TrackerSample s;
  CanFrame drive;
  ASSERT_EQ(encode(DriveMotionFeedback{1, 0.0, 0.0, 1}, drive), CodecStatus::kOk);
  EXPECT_FALSE(a.on_frame(drive, s));
  std::vector<CanFrame> frames = sample_frames(1, 1000, 0.0, 0.1);
  frames[1].data[0] ^= 1;
  EXPECT_EQ(feed(a, frames, s), 0);
  EXPECT_EQ(a.counters().rejects.of(CodecStatus::kUnknownId), 1u);
  EXPECT_EQ(a.counters().rejects.of(CodecStatus::kBadCrc), 1u);
}

}  // namespace
}  // namespace needle::can
