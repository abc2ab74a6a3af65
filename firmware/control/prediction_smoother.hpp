#pragma once
// Bumpless reference across GP posterior updates.
//
// Every accepted tracker sample (60 Hz, 0.1 mm noise) changes the GP posterior, so the predicted
// motion at a given time jumps by up to a few tenths of the noise; a reference that steps is one
// the tip cannot follow within 0.1 mm. The smoother keeps the reference continuous in time:
//
//   offset      = (smoothed point 1 of the last cycle) - P(0)         [same instant, Ts later]
//   smoothed(k) = P(k)      + offset exp(-k Ts / tau)
//   rate(k)     = P_rate(k) - offset / tau exp(-k Ts / tau)
//
// Between samples P is the same posterior shifted by one point, so the offset just decays by
// exp(-Ts / tau); at a sample the new posterior's jump becomes an offset that fades out over tau.
// The steady-state prediction is untouched: only the way it is reached changes.
#include "firmware/gp/motion_predictor.hpp"

namespace needle::control {

class PredictionSmoother {
 public:
  // tau_s > 0: time constant of the fade; <= 0 switches the smoother off (prediction passed
  // through).
  explicit PredictionSmoother(double tau_s = 0.0) { set_time_constant(tau_s); }
  void set_time_constant(double tau_s);
  // Forgets the last cycle: the next prediction is taken as it is.
  void reset() { have_previous_ = false; }

  // In place on the horizon prediction (mean and mean_rate, GP units). Call once per cycle.
  void apply(gp::HorizonPrediction& prediction);

  const gp::Coordinates& offset() const { return offset_; }

 private:
  double tau_s_ = 0.0;
  // exp(-k Ts / tau) per horizon point.
  Eigen::Matrix<double, 1, kHorizonPoints> decay_ =
      Eigen::Matrix<double, 1, kHorizonPoints>::Ones();
  bool have_previous_ = false;
  gp::Coordinates previous_point1_ = gp::Coordinates::Zero();
  gp::Coordinates offset_ = gp::Coordinates::Zero();
};

}  // namespace needle::control
