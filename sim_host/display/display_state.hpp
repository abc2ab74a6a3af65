#pragma once
// The display thread's view of the run: folds every DisplaySample that came through the ring
// into what the page shows (latest values, peaks since the last frame, the supervisor's
// transitions, the tracker's dropout rate, the GP prediction made 150 ms ago for "now") and
// encodes it as one JSON frame.
#include <cstdint>
#include <deque>
#include <string>

#include "sim_host/display/display_sample.hpp"

namespace needle::display {

class DisplayState {
 public:
  explicit DisplayState(double tracker_rate_hz, double dropout_window_s = 2.0);

  // Returns true when the supervisor's mode or reason changed with this sample.
  bool add(const DisplaySample& sample);
  // The frame of everything added so far; resets the peaks. ring_dropped: the ring's drop count.
  std::string frame(std::uint64_t ring_dropped);
  bool has_sample() const { return have_sample_; }
  std::uint64_t transitions() const { return transition_count_; }

 private:
  struct Transition {
    std::uint64_t id, cycle;
    std::uint32_t run;
    double t_s;
    std::uint8_t from, to, reason;
    std::int64_t wall_ms;
  };
  struct Prediction {
    double target_t_s;
    double mean_mm[3], std_mm[3];
  };
  struct TrackerCycle {
    double t_s;
    int accepted;
  };

  double tracker_rate_hz_, dropout_window_s_;
  bool have_sample_ = false;
  DisplaySample latest_;
  double innovation_peak_ = 0.0, step_us_peak_ = 0.0;
  std::deque<Transition> transitions_;  // newest last, a few kept
  std::uint64_t transition_count_ = 0;
  double mode_since_t_s_ = 0.0;
  std::deque<Prediction> pending_;  // predictions waiting for their target time
  bool have_now_prediction_ = false;
  Prediction now_prediction_{};  // made ~150 ms ago for the latest sample's time
  std::deque<TrackerCycle> tracker_window_;
  int accepted_in_window_ = 0;
};

}  // namespace needle::display
