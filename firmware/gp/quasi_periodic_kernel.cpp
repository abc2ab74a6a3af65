#include "firmware/gp/quasi_periodic_kernel.hpp"

#include <cmath>

namespace needle::gp {
namespace {
constexpr double kPi = 3.14159265358979323846;

bool in_range(double v, double lo, double hi) { return v >= lo && v <= hi; }
}  // namespace

HyperparameterError validate(const QuasiPeriodicHyperparameters& h) {
  const double values[] = {h.signal_variance, h.length_scale_s, h.periodic_length_scale, h.period_s,
                           h.noise_variance};
  for (double v : values) {
    if (!std::isfinite(v)) return HyperparameterError::kNotFinite;
  }
  if (!(h.signal_variance > 0.0) || h.signal_variance > 1e8)
    return HyperparameterError::kSignalVarianceOutOfRange;
  if (!in_range(h.length_scale_s, 1e-3, 1e6)) return HyperparameterError::kLengthScaleOutOfRange;
  if (!in_range(h.periodic_length_scale, 1e-2, 1e3))
    return HyperparameterError::kPeriodicLengthScaleOutOfRange;
  if (!in_range(h.period_s, 1e-2, 1e4)) return HyperparameterError::kPeriodOutOfRange;
  if (!in_range(h.noise_variance, 1e-8 * h.signal_variance, 1e8))
    return HyperparameterError::kNoiseVarianceOutOfRange;
  return HyperparameterError::kNone;
}

const char* describe(HyperparameterError error) {
  switch (error) {
    case HyperparameterError::kNone:
      return "ok";
    case HyperparameterError::kNotFinite:
      return "a hyperparameter is NaN or infinite";
    case HyperparameterError::kSignalVarianceOutOfRange:
      return "signal variance c not in (0, 1e8]";
    case HyperparameterError::kLengthScaleOutOfRange:
      return "length scale l not in [1e-3, 1e6] s";
    case HyperparameterError::kPeriodicLengthScaleOutOfRange:
      return "periodic length scale lp not in [1e-2, 1e3]";
    case HyperparameterError::kPeriodOutOfRange:
      return "period p not in [1e-2, 1e4] s";
    case HyperparameterError::kNoiseVarianceOutOfRange:
      return "noise variance sn2 not in [1e-8 c, 1e8]";
  }
  return "unknown hyperparameter error";
}

QuasiPeriodicKernel::QuasiPeriodicKernel(const QuasiPeriodicHyperparameters& h)
    : h_(h),
      inv_two_l2_(1.0 / (2.0 * h.length_scale_s * h.length_scale_s)),
      inv_l2_(1.0 / (h.length_scale_s * h.length_scale_s)),
      two_over_lp2_(2.0 / (h.periodic_length_scale * h.periodic_length_scale)),
      half_phase_per_s_(kPi / h.period_s),
      rate_coefficient_(4.0 * kPi /
                        (h.period_s * h.periodic_length_scale * h.periodic_length_scale)) {}

double QuasiPeriodicKernel::value(double tau_s) const {
  return h_.signal_variance * std::exp(log_shape(tau_s, std::sin(half_phase_per_s_ * tau_s)));
}

double QuasiPeriodicKernel::derivative(double tau_s) const {
  const double angle = half_phase_per_s_ * tau_s;
  const double s = std::sin(angle);
  const double c = std::cos(angle);
  return h_.signal_variance * std::exp(log_shape(tau_s, s)) * log_shape_rate(tau_s, s, c);
}

}  // namespace needle::gp
