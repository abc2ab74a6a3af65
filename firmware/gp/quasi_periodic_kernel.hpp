#pragma once
// Quasi-periodic covariance of one GP axis (time as input), in scikit-learn's conventions:
//
//   k(tau) = c * exp(-tau^2 / (2 l^2)) * exp(-2 sin^2(pi tau / p) / lp^2)     (+ sn2 if tau = 0)
//          = ConstantKernel(c) * RBF(l) * ExpSineSquared(lp, p) + WhiteKernel(sn2)
//
// GPy and GPflow write the periodic factor as exp(-sin^2(pi tau/p) / (2 lp'^2)), i.e. their
// length-scale is half of lp; GPyTorch's is lp^2 / 2 (square). Parameter files store lp as
// scikit-learn does, so numbers from the oracles can be used unchanged.
namespace needle::gp {

// Hyperparameters of one axis. The value unit (mm or deg) is the axis's own.
struct QuasiPeriodicHyperparameters {
  double signal_variance = 1.0;        // c, unit^2
  double length_scale_s = 10.0;        // l, envelope of the periodic part
  double periodic_length_scale = 1.0;  // lp, dimensionless (scikit-learn ExpSineSquared)
  double period_s = 4.0;               // p, breathing period
  double noise_variance = 0.01;        // sn2, unit^2, measurement noise
};

enum class HyperparameterError {
  kNone,
  kNotFinite,
  kSignalVarianceOutOfRange,       // not in (0, 1e8]
  kLengthScaleOutOfRange,          // not in [1e-3, 1e6] s
  kPeriodicLengthScaleOutOfRange,  // not in [1e-2, 1e3]
  kPeriodOutOfRange,               // not in [1e-2, 1e4] s
  kNoiseVarianceOutOfRange,        // not in [1e-8 c, 1e8]: below, the window matrix is too
                                   // ill-conditioned
};

// Checks that the hyperparameters are finite and inside the ranges the predictor is built for.
HyperparameterError validate(const QuasiPeriodicHyperparameters& h);
const char* describe(HyperparameterError error);

class QuasiPeriodicKernel {
 public:
  QuasiPeriodicKernel() : QuasiPeriodicKernel(QuasiPeriodicHyperparameters{}) {}
  // The hyperparameters must have passed validate().
  explicit QuasiPeriodicKernel(const QuasiPeriodicHyperparameters& h);

  // Latent covariance k(tau), noise excluded.
  double value(double tau_s) const;
  // d k / d tau (derivative with respect to the first time argument).
  double derivative(double tau_s) const;

  // The log of k(tau)/c, given tau and sin(pi tau / p) (lets callers advance the sine by
  // rotation instead of calling sin()).
  double log_shape(double tau_s, double sin_half_phase) const {
    return -tau_s * tau_s * inv_two_l2_ - sin_half_phase * sin_half_phase * two_over_lp2_;
  }
  // (d k / d tau) / k, given tau, sin(pi tau / p) and cos(pi tau / p).
  double log_shape_rate(double tau_s, double sin_half_phase, double cos_half_phase) const {
    return -tau_s * inv_l2_ - rate_coefficient_ * sin_half_phase * cos_half_phase;
  }

  double prior_variance() const { return h_.signal_variance; }  // k(0)
  double noise_variance() const { return h_.noise_variance; }
  double half_phase_per_s() const { return half_phase_per_s_; }  // pi / p
  const QuasiPeriodicHyperparameters& hyperparameters() const { return h_; }

 private:
  QuasiPeriodicHyperparameters h_;
  double inv_two_l2_;        // 1 / (2 l^2)
  double inv_l2_;            // 1 / l^2
  double two_over_lp2_;      // 2 / lp^2
  double half_phase_per_s_;  // pi / p
  double rate_coefficient_;  // 4 pi / (p lp^2)
};

}  // namespace needle::gp
