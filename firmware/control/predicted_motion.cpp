#include "firmware/control/predicted_motion.hpp"

#include <cmath>

#include "firmware/robot/types.hpp"

namespace needle::control {
namespace {

constexpr double kMmToM = 1e-3;
constexpr double kDegToRad = robot::kPi / 180.0;

double blend_at(const MotionBlend& blend, int k, double& rate_out) {
  const double s = blend.first + k * kSamplePeriod_s * blend.rate_per_s;
  if (s <= 0.0) {
    rate_out = 0.0;
    return 0.0;
  }
  if (s >= 1.0) {
    rate_out = 0.0;
    return 1.0;
  }
  rate_out = blend.rate_per_s;
  return s;
}

}  // namespace

gp::Coordinates coordinates_to_si(const gp::Coordinates& mm_deg) {
  gp::Coordinates si;
  si.head<3>() = mm_deg.head<3>() * kMmToM;
  si.tail<3>() = mm_deg.tail<3>() * kDegToRad;
  return si;
}

void motion_from_prediction(const gp::HorizonPrediction& prediction, const MotionBlend& blend,
                            clik::PredictedTargetMotion& out) {
  for (int k = 0; k < kHorizonPoints; ++k) {
    double ds = 0.0;
    const double s = blend_at(blend, k, ds);
    for (int i = 0; i < clik::kMotionCoordinates; ++i) {
      const double unit = i < 3 ? kMmToM : kDegToRad;
      const double mean = prediction.mean(i, k) * unit;
      const double rate = prediction.mean_rate(i, k) * unit;
      out.mean(k, i) = s * mean;
      out.rate(k, i) = s * rate + ds * mean;
    }
  }
}

void motion_held(const gp::Coordinates& last_measurement, const MotionBlend& blend,
                 clik::PredictedTargetMotion& out) {
  const gp::Coordinates si = coordinates_to_si(last_measurement);
  for (int k = 0; k < kHorizonPoints; ++k) {
    double ds = 0.0;
    const double s = blend_at(blend, k, ds);
    for (int i = 0; i < clik::kMotionCoordinates; ++i) {
      out.mean(k, i) = s * si(i);
      out.rate(k, i) = ds * si(i);
    }
  }
}

bool is_finite(const clik::PredictedTargetMotion& motion) {
  return motion.mean.allFinite() && motion.rate.allFinite();
}

}  // namespace needle::control
