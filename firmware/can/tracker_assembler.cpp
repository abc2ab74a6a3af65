#include "firmware/can/tracker_assembler.hpp"

#include <cmath>

#include "firmware/can/bus_layout.hpp"

namespace needle::can {
namespace {
constexpr std::uint8_t kAllParts = 0x0F;
}  // namespace

void TrackerAssembler::count_repeat(const CanFrame& frame, const CanFrame& taken) {
  if (frame != taken) {
    ++counters_.rejects.conflicting;
  } else {
    ++counters_.rejects.stale;
  }
}

void TrackerAssembler::reset() {
  counters_ = TrackerCounters{};
  parts_ = 0;
  have_last_ = false;
}

bool TrackerAssembler::on_frame(const CanFrame& frame, TrackerSample& sample) {
  const MessageKind kind = classify(frame.id).kind;
  CodecStatus status = CodecStatus::kUnknownId;
  std::uint8_t sequence = 0;
  int part = -1;
  TrackerHeader header;
  TrackerPositionXy xy;
  TrackerPositionZQw zqw;
  TrackerQuaternionXyz qxyz;
  switch (kind) {
    case MessageKind::kTrackerHeader:
      status = decode(frame, header);
      sequence = header.sequence;
      part = 0;
      break;
    case MessageKind::kTrackerPositionXy:
      status = decode(frame, xy);
      sequence = xy.sequence;
      part = 1;
      break;
    case MessageKind::kTrackerPositionZQw:
      status = decode(frame, zqw);
      sequence = zqw.sequence;
      part = 2;
      break;
    case MessageKind::kTrackerQuaternionXyz:
      status = decode(frame, qxyz);
      sequence = qxyz.sequence;
      part = 3;
      break;
    default:
      break;
  }
  if (status != CodecStatus::kOk) {
    counters_.rejects.count(status == CodecStatus::kWrongKind ? CodecStatus::kUnknownId : status);
    return false;
  }
  if (have_last_ && sequence == last_sequence_) {  // a frame of a sample already delivered
    count_repeat(frame, delivered_frames_[part]);
    return false;
  }
  if (parts_ != 0 && sequence != partial_.sequence) {  // the previous sample lost a frame
    ++counters_.incomplete;
    parts_ = 0;
  }
  const std::uint8_t bit = static_cast<std::uint8_t>(1u << part);
  if ((parts_ & bit) != 0) {  // duplicate within the sample: keep the first
    count_repeat(frame, partial_frames_[part]);
    return false;
  }
  partial_.sequence = sequence;
  partial_frames_[part] = frame;
  switch (part) {
    case 0:
      partial_.timestamp_us = header.timestamp_us;
      partial_.pose_valid = (header.flags & tracker_flags::kPoseValid) != 0;
      partial_.partly_occluded = (header.flags & tracker_flags::kPartlyOccluded) != 0;
      partial_.fit_rms_m = header.fit_rms_m;
      break;
    case 1:
      partial_.position_m[0] = xy.x_m;
      partial_.position_m[1] = xy.y_m;
      break;
    case 2:
      partial_.position_m[2] = zqw.z_m;
      partial_.quaternion_wxyz[0] = zqw.qw;
      break;
    default:
      partial_.quaternion_wxyz[1] = qxyz.qx;
      partial_.quaternion_wxyz[2] = qxyz.qy;
      partial_.quaternion_wxyz[3] = qxyz.qz;
      break;
  }
  parts_ = static_cast<std::uint8_t>(parts_ | bit);
  if (parts_ != kAllParts) return false;
  parts_ = 0;
  return finish(sample);
}

bool TrackerAssembler::finish(TrackerSample& sample) {
  if (have_last_ && static_cast<std::int32_t>(partial_.timestamp_us - last_timestamp_us_) <= 0) {
    ++counters_.timestamp_not_increasing;
    return false;
  }
  if (partial_.pose_valid) {
    double norm2 = 0.0;
    for (double c : partial_.quaternion_wxyz) norm2 += c * c;
    const double norm = std::sqrt(norm2);
    if (!(std::fabs(norm - 1.0) <= limit::kQuaternionNormTolerance)) {
      ++counters_.bad_quaternion;
      return false;
    }
    for (double& c : partial_.quaternion_wxyz) c /= norm;
  }
  if (have_last_) {
    const std::uint8_t expected = static_cast<std::uint8_t>(last_sequence_ + 1);
    counters_.rejects.sequence_gaps += static_cast<std::uint8_t>(partial_.sequence - expected);
  }
  have_last_ = true;
  for (int i = 0; i < 4; ++i) delivered_frames_[i] = partial_frames_[i];
  last_sequence_ = partial_.sequence;
  last_timestamp_us_ = partial_.timestamp_us;
  ++counters_.samples;
  sample = partial_;
  return true;
}

}  // namespace needle::can
