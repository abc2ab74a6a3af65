#include "firmware/control/prediction_smoother.hpp"

#include <cmath>

namespace needle::control {

void PredictionSmoother::set_time_constant(double tau_s) {
  tau_s_ = std::isfinite(tau_s) && tau_s > 0.0 ? tau_s : 0.0;
  for (int k = 0; k < kHorizonPoints; ++k)
    decay_(k) = tau_s_ > 0.0 ? std::exp(-k * kSamplePeriod_s / tau_s_) : 0.0;
  have_previous_ = false;
  offset_.setZero();
}

void PredictionSmoother::apply(gp::HorizonPrediction& prediction) {
  if (tau_s_ <= 0.0) return;
  offset_ = have_previous_ ? gp::Coordinates(previous_point1_ - prediction.mean.col(0))
                           : gp::Coordinates::Zero();
  if (!offset_.allFinite()) offset_.setZero();  // never carry a NaN into the next cycles
  prediction.mean.noalias() += offset_ * decay_;
  prediction.mean_rate.noalias() -= (offset_ / tau_s_) * decay_;
  previous_point1_ = prediction.mean.col(1);
  have_previous_ = prediction.mean.col(1).allFinite();
}

}  // namespace needle::control
