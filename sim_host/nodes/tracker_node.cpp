#include "sim_host/nodes/tracker_node.hpp"

#include <cmath>

#include "firmware/can/bus_layout.hpp"

namespace needle::sim {

TrackerPose SinusoidalBreathing::pose(double t_s) {
  TrackerPose p;
  p.position_m = {0.45, -0.10, 0.30 + amplitude_m_ * std::sin(2.0 * M_PI * t_s / period_s_)};
  const double tilt_rad = 0.02 * std::sin(2.0 * M_PI * t_s / period_s_);  // small rotation about x
  p.quaternion_wxyz = {std::cos(tilt_rad / 2), std::sin(tilt_rad / 2), 0.0, 0.0};
  return p;
}

TrackerNode::TrackerNode(hal::CanPort& port, TrackerSource& source, double rate_hz)
    : CanOpenNode(can::kTrackerNode, port), source_(source), period_s_(1.0 / rate_hz) {}

void TrackerNode::on_reset_communication() {
  next_sample_s_ = 0.0;
  sequence_ = 0;
  have_last_frames_ = false;
}

void TrackerNode::produce(double now_s) {
  if (nmt_state() != can::cia301::NmtState::kOperational) {
    next_sample_s_ = now_s;
    return;
  }
  const double latency_s = source_.latency_s();
  for (int guard = 0; guard < 8 && now_s + 1e-9 >= next_sample_s_ + latency_s; ++guard) {
    const double t = next_sample_s_;
    const TrackerPose pose = source_.pose(t);
    if (pose.repeat_previous) {  // frozen: the last sample again, sequence not advanced
      if (have_last_frames_) {
        for (const can::CanFrame& frame : last_frames_) send(frame);
      }
      next_sample_s_ += period_s_;
      continue;
    }
    const std::uint8_t seq = sequence_++;
    if (pose.lost) {  // dropout: nothing on the bus, the sequence number is gone
      next_sample_s_ += period_s_;
      continue;
    }
    std::uint8_t flags = 0;
    if (pose.valid) flags |= can::tracker_flags::kPoseValid;
    if (pose.partly_occluded) flags |= can::tracker_flags::kPartlyOccluded;
    can::CanFrame f[4];
    const auto stamp = static_cast<std::uint32_t>(
        static_cast<std::uint64_t>(std::llround(std::fmax(0.0, t + pose.timestamp_shift_s) * 1e6)) &
        0xFFFFFFFFu);
    bool ok = can::encode(can::TrackerHeader{stamp, flags, pose.fit_rms_m, seq}, f[0]) ==
              can::CodecStatus::kOk;
    ok = ok && can::encode(can::TrackerPositionXy{pose.position_m[0], pose.position_m[1], seq},
                           f[1]) == can::CodecStatus::kOk;
    ok =
        ok && can::encode(can::TrackerPositionZQw{pose.position_m[2], pose.quaternion_wxyz[0], seq},
                          f[2]) == can::CodecStatus::kOk;
    ok = ok &&
         can::encode(can::TrackerQuaternionXyz{pose.quaternion_wxyz[1], pose.quaternion_wxyz[2],
                                               pose.quaternion_wxyz[3], seq},
                     f[3]) == can::CodecStatus::kOk;
    if (ok) {
      for (int i = 0; i < 4; ++i) {
        send(f[i]);
        last_frames_[i] = f[i];
      }
      have_last_frames_ = true;
      ++samples_sent_;
    }
    next_sample_s_ += period_s_;
  }
}

}  // namespace needle::sim
