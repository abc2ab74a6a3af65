#include "codegen/gp/hyperparameter_fit.hpp"

#include <LBFGSB.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace needle::codegen {
namespace {

constexpr const char* kParameterNames[5] = {"signal_variance", "length_scale_s",
                                            "periodic_length_scale", "period_s", "noise_variance"};
constexpr double kOnBoundLogTolerance = 1e-3;

FitSegment centred_segment(const std::vector<double>& t, const std::vector<double>& y) {
  FitSegment s;
  s.t_s = Eigen::Map<const Eigen::VectorXd>(t.data(), static_cast<Eigen::Index>(t.size()));
  s.y_centred = Eigen::Map<const Eigen::VectorXd>(y.data(), static_cast<Eigen::Index>(y.size()));
  s.y_centred.array() -= s.y_centred.mean();
  return s;
}

// -LML per sample (keeps the objective O(1) whatever the amount of data) and its gradient.
class Objective {
 public:
  explicit Objective(const std::vector<FitSegment>& segments) : segments_(segments) {
    for (const FitSegment& s : segments_) samples_ += static_cast<double>(s.t_s.size());
  }
  double operator()(const Eigen::VectorXd& x, Eigen::VectorXd& grad) {
    LogHyperparameters g;
    const double lml = segments_log_likelihood(segments_, from_log(x), &g);
    if (!std::isfinite(lml)) {
      grad.setZero();
      return 1e30;
    }
    grad = -g / samples_;
    return -lml / samples_;
  }

 private:
  const std::vector<FitSegment>& segments_;
  double samples_ = 0.0;
};

}  // namespace

std::vector<FitSegment> make_fit_segments(const std::vector<double>& t_s,
                                          const std::vector<double>& y, double t_begin,
                                          double t_end, double spacing_s, int window_samples) {
  std::vector<FitSegment> segments;
  std::vector<double> ts;
  std::vector<double> ys;
  double last = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < t_s.size(); ++i) {
    if (t_s[i] < t_begin || t_s[i] >= t_end || t_s[i] - last < spacing_s) continue;
    last = t_s[i];
    ts.push_back(t_s[i]);
    ys.push_back(y[i]);
    if (static_cast<int>(ts.size()) == window_samples) {
      segments.push_back(centred_segment(ts, ys));
      ts.clear();
      ys.clear();
    }
  }
  if (segments.empty() && ts.size() >= 20) segments.push_back(centred_segment(ts, ys));
  return segments;
}

double estimate_period_s(const std::vector<double>& t_s, const std::vector<double>& y,
                         double t_begin, double t_end, double min_period_s, double max_period_s) {
  const double dt = 0.05;
  std::vector<double> u;
  std::size_t j = 0;
  for (double t = t_begin; t < t_end; t += dt) {
    while (j + 1 < t_s.size() && t_s[j + 1] <= t) ++j;
    if (j + 1 >= t_s.size() || t < t_s[0]) continue;
    const double f = (t - t_s[j]) / (t_s[j + 1] - t_s[j]);
    u.push_back(y[j] + f * (y[j + 1] - y[j]));
  }
  const auto max_lag = static_cast<std::size_t>(max_period_s / dt) + 2;
  if (u.size() < 2 * max_lag) return -1.0;
  double mean = 0.0;
  for (double v : u) mean += v;
  mean /= static_cast<double>(u.size());
  for (double& v : u) v -= mean;
  std::vector<double> r(max_lag + 1, 0.0);
  for (std::size_t lag = 0; lag <= max_lag; ++lag) {
    double sum = 0.0;
    for (std::size_t i = 0; i + lag < u.size(); ++i) sum += u[i] * u[i + lag];
    r[lag] = sum / static_cast<double>(u.size() - lag);
  }
  bool crossed = false;
  for (std::size_t lag = 1; lag < max_lag; ++lag) {
    if (r[lag] < 0.0) crossed = true;
    const double period = static_cast<double>(lag) * dt;
    if (!crossed || period < min_period_s || period > max_period_s) continue;
    if (r[lag] > r[lag - 1] && r[lag] >= r[lag + 1] && r[lag] > 0.0) {
      // Parabola through the peak and its neighbours.
      const double denominator = r[lag - 1] - 2.0 * r[lag] + r[lag + 1];
      const double shift = denominator < 0.0 ? 0.5 * (r[lag - 1] - r[lag + 1]) / denominator : 0.0;
      return (static_cast<double>(lag) + shift) * dt;
    }
  }
  return -1.0;
}

double estimate_noise_variance(const std::vector<double>& y) {
  if (y.size() < 3) return 0.0;
  double sum = 0.0;
  for (std::size_t i = 1; i + 1 < y.size(); ++i) {
    const double d2 = y[i + 1] - 2.0 * y[i] + y[i - 1];
    sum += d2 * d2;
  }
  return sum / static_cast<double>(y.size() - 2) / 6.0;  // var(e1 - 2 e2 + e3) = 6 sn2
}

double segments_log_likelihood(const std::vector<FitSegment>& segments,
                               const gp::QuasiPeriodicHyperparameters& h,
                               LogHyperparameters* gradient) {
  double lml = 0.0;
  if (gradient != nullptr) gradient->setZero();
  for (const FitSegment& s : segments) {
    LogHyperparameters g;
    lml += window_log_likelihood(s.t_s, s.y_centred, h, gradient != nullptr ? &g : nullptr);
    if (gradient != nullptr) *gradient += g;
  }
  return lml;
}

namespace {

constexpr int kStartDesigns = 6;
using StartDesigns = std::array<gp::QuasiPeriodicHyperparameters, kStartDesigns>;

// Start designs: the autocorrelation period with three envelope/shape combinations, then half
// and twice that period (the autocorrelation may pick a harmonic). Sets the fit's counts and
// period guess, and warns when the period guess is out of bounds.
StartDesigns start_designs(const std::vector<FitSegment>& segments, double period_guess_s,
                           double noise_guess, const FitOptions& options, AxisFit& fit) {
  fit.segments = static_cast<int>(segments.size());
  double variance = 0.0;
  for (const FitSegment& s : segments) {
    fit.samples += static_cast<int>(s.t_s.size());
    variance += s.y_centred.squaredNorm();
  }
  variance /= fit.samples;
  double p0 = period_guess_s;
  if (!(p0 >= options.bounds.lower.period_s && p0 <= options.bounds.upper.period_s)) {
    fit.warnings.push_back("no period found in the data's autocorrelation: starting from 4 s");
    p0 = 4.0;
  }
  fit.period_guess_s = p0;
  const double c0 = std::clamp(variance, options.bounds.lower.signal_variance * 10,
                               options.bounds.upper.signal_variance / 10);
  const double sn0 = std::clamp(noise_guess > 0.0 ? noise_guess : 0.01 * c0,
                                options.bounds.lower.noise_variance * 10,
                                options.bounds.upper.noise_variance / 10);
  return {{{c0, 3.0 * p0, 1.0, p0, sn0},
           {c0, 10.0 * p0, 0.6, p0, sn0},
           {c0, 3.0 * p0, 2.0, p0, sn0},
           {c0, 3.0 * p0, 1.0, 0.5 * p0, sn0},
           {c0, 3.0 * p0, 1.0, 2.0 * p0, sn0},
           {c0, 1.0, 1.0, p0, sn0}}};
}

// One L-BFGS-B run from a start design, in log space within the bounds.
FitStart run_start(const gp::QuasiPeriodicHyperparameters& design,
                   const std::vector<FitSegment>& segments, Objective& objective,
                   const LBFGSpp::LBFGSBParam<double>& param, const LogHyperparameters& lower,
                   const LogHyperparameters& upper, int max_iterations) {
  FitStart start;
  start.initial = design;
  Eigen::VectorXd x = to_log(start.initial).cwiseMax(lower).cwiseMin(upper);
  double fx = 0.0;
  try {
    LBFGSpp::LBFGSBSolver<double> solver(param);
    start.iterations = solver.minimize(objective, x, fx, lower, upper);
    start.converged = start.iterations < max_iterations;
  } catch (const std::exception& e) {
    // Line-search failures near the optimum are common; keep the point reached.
    start.failure = e.what();
    Eigen::VectorXd g(5);
    fx = objective(x, g);
  }
  start.result = from_log(x);
  start.lml = segments_log_likelihood(segments, start.result, nullptr);
  for (int i = 0; i < 5; ++i) {
    if (x(i) - lower(i) < kOnBoundLogTolerance || upper(i) - x(i) < kOnBoundLogTolerance) {
      start.on_bound.push_back(kParameterNames[i]);
    }
  }
  return start;
}

// The chosen start's result, with warnings when it (or a rejected better one) is on a bound.
void take_chosen_start(const FitStart& chosen, AxisFit& fit) {
  fit.hyperparameters = chosen.result;
  fit.lml = chosen.lml;
  fit.on_bound = !chosen.on_bound.empty();
  fit.on_bound_names = chosen.on_bound;
  if (fit.on_bound) {
    std::string names;
    for (const std::string& n : chosen.on_bound) names += (names.empty() ? "" : ", ") + n;
    fit.warnings.push_back(
        "WARNING: every start ended on a bound; the best one on: " + names +
        " (the periodic part may have collapsed: check the window spacing and the data)");
  }
  for (const FitStart& s : fit.starts) {
    if (&s != &chosen && s.lml > chosen.lml + 1e-6 && !s.on_bound.empty()) {
      fit.warnings.push_back("a start with higher LML ended on a bound and was rejected");
      break;
    }
  }
}

}  // namespace

AxisFit fit_axis(const std::vector<FitSegment>& segments, double period_guess_s, double noise_guess,
                 const FitOptions& options) {
  if (segments.empty()) throw std::invalid_argument("fit_axis: no fit segments (trace too short?)");
  AxisFit fit;
  const StartDesigns designs = start_designs(segments, period_guess_s, noise_guess, options, fit);
  const int starts = std::clamp(options.starts, 1, kStartDesigns);
  const LogHyperparameters lower = to_log(options.bounds.lower);
  const LogHyperparameters upper = to_log(options.bounds.upper);

  LBFGSpp::LBFGSBParam<double> param;
  param.epsilon = 1e-6;
  param.epsilon_rel = 1e-6;
  param.delta = 1e-10;
  param.past = 3;
  param.max_iterations = options.max_iterations;
  Objective objective(segments);
  // The best start: inside the bounds before on a bound, then the highest LML.
  int best = -1;
  bool best_inside = false;
  for (int s = 0; s < starts; ++s) {
    FitStart start = run_start(designs[static_cast<std::size_t>(s)], segments, objective, param,
                               lower, upper, options.max_iterations);
    const bool inside = start.on_bound.empty();
    const bool better =
        best < 0 || (inside && !best_inside) ||
        (inside == best_inside && start.lml > fit.starts[static_cast<std::size_t>(best)].lml);
    if (std::isfinite(start.lml) && better) {
      best = s;
      best_inside = inside;
    }
    fit.starts.push_back(start);
  }
  if (best < 0) throw std::runtime_error("fit_axis: every start failed");
  take_chosen_start(fit.starts[static_cast<std::size_t>(best)], fit);
  return fit;
}

}  // namespace needle::codegen
