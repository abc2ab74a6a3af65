#pragma once
// Calibrates the predictor's band on the errors it has already made. With frozen
// hyperparameters the GP's variance does not depend on the data, so on real breathing its band
// is overconfident on irregular breaths and too wide on calm ones. Each prediction (target
// time, mean, predictive variance incl. noise) is kept until the tracker has passed its target
// time; the measurement there (linear between the two samples around it) gives the standardised
// error z = (y - mean) / sd, and the band's variance is scaled by the mean of z^2 over the
// errors known so far, forgotten with time constant memory_s. Causal: only errors whose target
// time has passed count. Per axis, fixed size, no heap.
//
// Chosen on the 18 real traces (firmware/gp/README.md, "Band"): memory 20 s, scale clamped to
// [0.25, 25] (the stacked mean's errors are smaller than the GP variance says: 0.5 left one axis
// at 98.4 %); coverage of +-2 sd then within 90-98 % on every file and axis (README.md).
#include <cstdint>

#include "firmware/gp/pose_coordinates.hpp"

namespace needle::gp {

struct BandCalibrationConfig {
  double memory_s = 20.0;   // time constant of the forgetting
  double min_scale = 0.25;  // variance scale clamp
  double max_scale = 25.0;
  double min_weight = 3.0;  // forgotten count of scored errors below which the scale is 1
  double max_gap_s = 0.5;   // no measurement interpolated across a longer tracker gap
};

class BandCalibration {
 public:
  // Up to this many predictions wait for their target time (the controller records at most one
  // per 5 ms cycle for 150 ms ahead: 31); when full (a tracker gap), the earliest target gives way.
  static constexpr int kPending = 40;

  // False for a non-finite or non-positive setting, or a clamp with max below min.
  static bool valid(const BandCalibrationConfig& config);
  // False (and the calibration unchanged) if not valid().
  bool configure(const BandCalibrationConfig& config);
  // Forgets every prediction and error, keeps the configuration.
  void reset();

  // A prediction for target_t_s (tracker clock): mean and predictive variance (noise
  // included) per axis. Ignored if not finite, a variance is not positive, or the target time
  // is not after the newest measurement.
  void record(double target_t_s, const Coordinates& mean, const Coordinates& variance);
  // An accepted measurement: scores every waiting prediction whose target time it passed.
  // Ignored if not finite or not later than the previous one.
  void observe(double t_s, const Coordinates& value);

  // Factor on the predictive variance per axis: the forgotten mean of z^2, clamped; 1 until
  // min_weight errors are known.
  Coordinates variance_scale() const;
  double scored_weight() const { return weight_; }  // forgotten count of scored errors
  std::uint32_t scored() const { return scored_; }  // errors scored since reset

 private:
  struct Pending {
    double target_t_s;
    Coordinates mean;
    Coordinates variance;
  };
  void score(const Pending& p, double t_s, const Coordinates& value);

  BandCalibrationConfig config_;
  Pending pending_[kPending];  // pending_[0, count_), in no particular order
  int count_ = 0;
  bool have_previous_ = false;
  double previous_t_s_ = 0.0;
  Coordinates previous_value_ = Coordinates::Zero();
  Coordinates z2_sum_ = Coordinates::Zero();  // forgotten sums at last_scored_t_s_
  double weight_ = 0.0;
  double last_scored_t_s_ = 0.0;
  std::uint32_t scored_ = 0;
};

}  // namespace needle::gp
