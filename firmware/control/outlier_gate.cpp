#include "firmware/control/outlier_gate.hpp"

#include <cmath>
#include <limits>

namespace needle::control {

double OutlierGate::position_residual_sigma(const gp::MotionPredictor& predictor, double t_s,
                                            const gp::Coordinates& coordinates,
                                            const gp::Coordinates& sd_scale) {
  if (!predictor.ready()) return 0.0;
  double worst = 0.0;
  const double s = predictor.phase_time(t_s);  // the GP axes run in breathing phase time
  for (int i = 0; i < 3; ++i) {
    const gp::SlidingWindowGp& axis = predictor.axis(i);
    axis.predict(s, kSamplePeriod_s, 1, gp::variance_at(0), scratch_);
    const double variance = scratch_.latent_variance(0) + axis.kernel().noise_variance();
    const double residual = coordinates(i) - scratch_.mean(0);
    // A non-finite prediction or variance cannot vouch for the sample: reject it (infinity).
    if (!std::isfinite(residual) || !(variance > 0.0) || !std::isfinite(variance))
      return std::numeric_limits<double>::infinity();
    const double z = std::fabs(residual) / (sd_scale(i) * std::sqrt(variance));
    if (z > worst) worst = z;
  }
  return worst;
}

}  // namespace needle::control
