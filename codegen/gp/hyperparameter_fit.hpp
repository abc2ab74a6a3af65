#pragma once
// Offline fit of one axis's hyperparameters: maximise the summed log marginal likelihood of
// fit segments, each a window exactly as the online predictor sees it (samples decimated to
// the window spacing, n_D per segment, centred by its own mean), with L-BFGS-B (LBFGSpp) on log
// parameters with analytic gradients. The likelihood has several optima (DESIGN.md 3): the
// period start comes from the autocorrelation of the data, several starts are run, and fits that
// end on a bound are rejected when another start ends inside.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "codegen/gp/window_likelihood.hpp"
#include "firmware/gp/quasi_periodic_kernel.hpp"

namespace needle::codegen {

struct FitSegment {
  Eigen::VectorXd t_s;
  Eigen::VectorXd y_centred;
};

// Decimates (t, y) inside [t_begin, t_end) to samples >= spacing_s apart and cuts consecutive
// segments of window_samples (an incomplete tail is dropped; if the data holds less than one
// window, one shorter segment is returned when it has >= 20 samples).
std::vector<FitSegment> make_fit_segments(const std::vector<double>& t_s,
                                          const std::vector<double>& y, double t_begin,
                                          double t_end, double spacing_s, int window_samples);

// Period from the first autocorrelation peak after the first zero crossing, searched in
// [min_period_s, max_period_s] on the data resampled to 50 ms. Returns <= 0 if there is none.
double estimate_period_s(const std::vector<double>& t_s, const std::vector<double>& y,
                         double t_begin, double t_end, double min_period_s, double max_period_s);

// Noise variance from second differences of the raw samples (smooth motion cancels).
double estimate_noise_variance(const std::vector<double>& y);

struct FitBounds {
  gp::QuasiPeriodicHyperparameters lower{1e-4, 0.5, 0.05, 1.0, 1e-6};
  gp::QuasiPeriodicHyperparameters upper{1e4, 1e3, 20.0, 10.0, 10.0};
};

struct FitOptions {
  FitBounds bounds;
  int starts = 4;  // start designs tried (see hyperparameter_fit.cpp)
  int max_iterations = 150;
};

struct FitStart {
  gp::QuasiPeriodicHyperparameters initial;
  gp::QuasiPeriodicHyperparameters result;
  double lml = 0.0;
  int iterations = 0;
  bool converged = false;
  std::vector<std::string> on_bound;  // names of parameters that ended on a bound
  std::string failure;                // optimiser error, if any
};

struct AxisFit {
  gp::QuasiPeriodicHyperparameters hyperparameters;
  double lml = 0.0;  // summed over segments
  int segments = 0;
  int samples = 0;
  double period_guess_s = 0.0;
  bool on_bound = false;  // the chosen fit ends on a bound (no start ended inside)
  std::vector<std::string> on_bound_names;
  std::vector<FitStart> starts;
  std::vector<std::string> warnings;
};

// Summed LML of the segments and its gradient (per log parameter).
double segments_log_likelihood(const std::vector<FitSegment>& segments,
                               const gp::QuasiPeriodicHyperparameters& h,
                               LogHyperparameters* gradient);

// Throws std::invalid_argument if there are no segments.
AxisFit fit_axis(const std::vector<FitSegment>& segments, double period_guess_s, double noise_guess,
                 const FitOptions& options);

}  // namespace needle::codegen
