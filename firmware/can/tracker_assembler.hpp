#pragma once
// Reassembles the tracker's pose samples from their four frames (header, xy, z+qw, qx..qz,
// bound by one sequence number) and validates the whole sample before anyone may use it.
// Spoofing: a frame repeating the sequence number of the sample being assembled or of the last
// delivered one is compared with the frame taken for that part: identical is a benign duplicate
// (rejects.stale), different is a second sender on the tracker's identifiers (rejects.conflicting).
#include <array>
#include <cstdint>

#include "firmware/can/can_frame.hpp"
#include "firmware/can/codec.hpp"

namespace needle::can {

struct TrackerSample {
  std::uint32_t timestamp_us = 0;  // tracker clock (wraps after 71.6 min; compare by difference)
  std::uint8_t sequence = 0;
  bool pose_valid = false;
  bool partly_occluded = false;
  double fit_rms_m = 0.0;
  std::array<double, 3> position_m{};                 // x, y, z
  std::array<double, 4> quaternion_wxyz{1, 0, 0, 0};  // normalised after validation
};

struct TrackerCounters {
  RejectCounters rejects;            // per-frame decode failures, duplicates (stale), gaps
  std::uint32_t samples = 0;         // complete, valid-format samples delivered
  std::uint32_t incomplete = 0;      // samples abandoned because a frame was missing
  std::uint32_t bad_quaternion = 0;  // |q| not 1 within tolerance on a valid pose
  std::uint32_t timestamp_not_increasing = 0;
};

class TrackerAssembler {
 public:
  // Feeds one tracker frame; returns true and fills `sample` when it completes a sample that
  // passed every check. Frames of other identifiers are counted as unknown and ignored.
  bool on_frame(const CanFrame& frame, TrackerSample& sample);
  const TrackerCounters& counters() const { return counters_; }
  void reset();

 private:
  bool finish(TrackerSample& sample);
  // Counts a repeat as stale (identical to the frame taken for its part) or conflicting.
  void count_repeat(const CanFrame& frame, const CanFrame& taken);

  TrackerCounters counters_;
  TrackerSample partial_;
  std::uint8_t parts_ = 0;             // bit i: frame i of the sample received
  CanFrame partial_frames_[4] = {};    // the frames taken for the sample being assembled
  CanFrame delivered_frames_[4] = {};  // those of the last delivered sample
  bool have_last_ = false;
  std::uint8_t last_sequence_ = 0;
  std::uint32_t last_timestamp_us_ = 0;
};

}  // namespace needle::can
