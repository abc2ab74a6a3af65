#pragma once
// A simulated optical-tracker gateway on the bus: every 1/rate seconds of node time it sends one
// pose sample as four E2E-protected frames (firmware/can/codec.hpp) sharing a sequence number.
// Where the pose comes from is a TrackerSource: the full simulator plugs in its breathing model.
#include <array>
#include <cstdint>
#include <memory>

#include "sim_host/nodes/canopen_node.hpp"

namespace needle::sim {

struct TrackerPose {
  bool valid = true;
  bool partly_occluded = false;
  std::array<double, 3> position_m{};
  std::array<double, 4> quaternion_wxyz{1, 0, 0, 0};
  double fit_rms_m = 1e-4;
  // The sample never reaches the bus (a tracker dropout): its sequence number is consumed, so
  // the receiver sees the gap. Default false: every sample is sent.
  bool lost = false;
  // Frozen gateway: instead of this sample the node re-sends its last one, frames, time stamp and
  // sequence number unchanged (nothing if none was sent yet).
  bool repeat_previous = false;
  // The time stamp sent is t + timestamp_shift_s (a tracker clock that jumped).
  double timestamp_shift_s = 0.0;
};

class TrackerSource {
 public:
  virtual ~TrackerSource() = default;
  virtual TrackerPose pose(double t_s) = 0;
  // Measurement latency: the sample stamped t is sent at the first SYNC at or after t + latency.
  virtual double latency_s() const { return 0.0; }
};

// Sinusoidal breathing along z around a fixed pose: z = z0 + a sin(2 pi t / T).
class SinusoidalBreathing final : public TrackerSource {
 public:
  SinusoidalBreathing(double amplitude_m = 0.005, double period_s = 4.0)
      : amplitude_m_(amplitude_m), period_s_(period_s) {}
  TrackerPose pose(double t_s) override;

 private:
  double amplitude_m_, period_s_;
};

class TrackerNode final : public CanOpenNode {
 public:
  TrackerNode(hal::CanPort& port, TrackerSource& source, double rate_hz = 60.0);
  // Sends the samples due up to now_s (called by the host after each SYNC or tick).
  void produce(double now_s);
  std::uint32_t samples_sent() const { return samples_sent_; }

 protected:
  std::uint32_t device_type() const override { return 0; }  // no device profile
  void on_reset_communication() override;

 private:
  TrackerSource& source_;
  double period_s_;
  double next_sample_s_ = 0.0;
  std::uint8_t sequence_ = 0;
  std::uint32_t samples_sent_ = 0;
  can::CanFrame last_frames_[4] = {};
  bool have_last_frames_ = false;
};

}  // namespace needle::sim
