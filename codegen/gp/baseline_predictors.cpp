#include "codegen/gp/baseline_predictors.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace needle::codegen {
namespace {

using Series = std::vector<gp::Coordinates>;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Series nan_series(std::size_t n) { return Series(n, gp::Coordinates::Constant(kNaN)); }

// Squared position error summed over the tuning samples (lower is better); infinity if a
// predictor has no prediction on one of them.
double tuning_error(const std::vector<double>& t, const Series& c, const Series& p,
                    const BaselineOptions& o) {
  double sum = 0.0;
  long count = 0;
  const int position_axes = std::min(o.axes, 3);
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] < o.select_begin_s || t[i] + o.horizon_s > o.fit_end_s ||
        t[i] + o.horizon_s > t.back())
      continue;
    const gp::Coordinates target = interpolate(t, c, t[i] + o.horizon_s);
    for (int a = 0; a < position_axes; ++a) {
      const double e = p[i](a) - target(a);
      if (!std::isfinite(e)) return std::numeric_limits<double>::infinity();
      sum += e * e;
    }
    ++count;
  }
  return count > 0 ? sum / static_cast<double>(count) : std::numeric_limits<double>::infinity();
}

Series linear(const std::vector<double>& t, const Series& c, int k, const BaselineOptions& o) {
  Series out = nan_series(t.size());
  for (std::size_t last = static_cast<std::size_t>(k - 1); last < t.size(); ++last) {
    const std::size_t first = last + 1 - static_cast<std::size_t>(k);
    double t_mean = 0.0;
    gp::Coordinates y_mean = gp::Coordinates::Zero();
    for (std::size_t i = first; i <= last; ++i) {
      t_mean += t[i];
      y_mean += c[i];
    }
    t_mean /= k;
    y_mean /= k;
    double stt = 0.0;
    gp::Coordinates sty = gp::Coordinates::Zero();
    for (std::size_t i = first; i <= last; ++i) {
      stt += (t[i] - t_mean) * (t[i] - t_mean);
      sty += (t[i] - t_mean) * (c[i] - y_mean);
    }
    out[last] = y_mean + (sty / stt) * (t[last] + o.horizon_s - t_mean);
  }
  return out;
}

// Measurement noise variance from second differences (smooth motion cancels), at least the
// variance of 0.1 mm quantisation.
double noise_variance(const Series& c, int axis) {
  double sum = 0.0;
  for (std::size_t i = 2; i < c.size(); ++i) {
    const double d = c[i](axis) - 2.0 * c[i - 1](axis) + c[i - 2](axis);
    sum += d * d;
  }
  const double v = c.size() > 2 ? sum / (6.0 * static_cast<double>(c.size() - 2)) : 0.0;
  return std::max(v, 0.01 / 12.0);
}

Series kalman(const std::vector<double>& t, const Series& c, double q, const BaselineOptions& o) {
  Series out = nan_series(t.size());
  for (int a = 0; a < o.axes; ++a) {
    const double r = noise_variance(c, a);
    double x0 = c[0](a), x1 = 0.0, p00 = r, p01 = 0.0, p11 = 1e4;
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (i > 0) {
        const double d = t[i] - t[i - 1];
        x0 += d * x1;
        p00 += 2.0 * d * p01 + d * d * p11 + q * d * d * d / 3.0;
        p01 += d * p11 + q * d * d / 2.0;
        p11 += q * d;
      }
      const double s = p00 + r, k0 = p00 / s, k1 = p01 / s, e = c[i](a) - x0;
      x0 += k0 * e;
      x1 += k1 * e;
      p11 -= k1 * p01;
      p01 -= k0 * p01;
      p00 -= k0 * p00;
      out[i](a) = x0 + x1 * o.horizon_s;
    }
  }
  return out;
}

// Rolling least squares: target rows are y(t_i + H) - y(t_i) of the axes in `targets`, inputs
// the lags of the axes in `inputs`; the normal equations of the rows known at t_m (t_i + H <= t_m)
// inside the window are kept by adding and removing rows.
void rolling_autoregression(const std::vector<double>& t, const Series& c, int lags,
                            const std::vector<int>& inputs, const std::vector<int>& targets,
                            const BaselineOptions& o, Series& out) {
  const auto n = t.size();
  const int dim = lags * static_cast<int>(inputs.size()) + 1;
  const int nt = static_cast<int>(targets.size());
  Eigen::MatrixXd x(static_cast<Eigen::Index>(n), dim);
  Eigen::MatrixXd z(static_cast<Eigen::Index>(n), nt);
  std::vector<char> has_target(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    int col = 0;
    for (int a : inputs)
      for (int j = 1; j <= lags; ++j)
        x(r, col++) = interpolate(t, c, t[i] - j * o.lag_step_s)(a) - c[i](a);
    x(r, col) = 1.0;
    has_target[i] = t[i] + o.horizon_s <= t.back();
    const gp::Coordinates ahead = interpolate(t, c, t[i] + o.horizon_s);
    for (int k = 0; k < nt; ++k)
      z(r, k) =
          ahead(targets[static_cast<std::size_t>(k)]) - c[i](targets[static_cast<std::size_t>(k)]);
  }
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(dim, dim), b = Eigen::MatrixXd::Zero(dim, nt);
  std::size_t hi = 0, lo = 0;
  long rows = 0;
  for (std::size_t m = 0; m < n; ++m) {
    for (; hi < n && t[hi] + o.horizon_s <= t[m]; ++hi) {
      if (!has_target[hi] || t[hi] < t[m] - o.ar_window_s) continue;
      const auto r = static_cast<Eigen::Index>(hi);
      a.noalias() += x.row(r).transpose() * x.row(r);
      b.noalias() += x.row(r).transpose() * z.row(r);
      ++rows;
    }
    for (; lo < hi && t[lo] < t[m] - o.ar_window_s; ++lo) {
      if (!has_target[lo]) continue;
      const auto r = static_cast<Eigen::Index>(lo);
      a.noalias() -= x.row(r).transpose() * x.row(r);
      b.noalias() -= x.row(r).transpose() * z.row(r);
      --rows;
    }
    if (lo > hi) lo = hi;
    if (rows < 3 * dim) continue;
    Eigen::MatrixXd regularised = a;
    regularised.diagonal().array() += 1e-6 * a.trace() / dim;
    const Eigen::MatrixXd coefficients = regularised.ldlt().solve(b);
    const Eigen::RowVectorXd step = x.row(static_cast<Eigen::Index>(m)) * coefficients;
    for (int k = 0; k < nt; ++k)
      out[m](targets[static_cast<std::size_t>(k)]) =
          c[m](targets[static_cast<std::size_t>(k)]) + step(k);
  }
}

Series autoregression(const std::vector<double>& t, const Series& c, int lags, bool cross_axes,
                      const BaselineOptions& o) {
  Series out = nan_series(t.size());
  std::vector<int> all;
  for (int a = 0; a < o.axes; ++a) all.push_back(a);
  if (cross_axes) {
    rolling_autoregression(t, c, lags, all, all, o, out);
  } else {
    for (int a = 0; a < o.axes; ++a) rolling_autoregression(t, c, lags, {a}, {a}, o, out);
  }
  return out;
}

// Keeps the candidate with the lowest tuning error.
struct Choice {
  double error = std::numeric_limits<double>::infinity();
  BaselinePrediction best;
  bool offer(const std::vector<double>& t, const Series& c, const BaselineOptions& o, Series p,
             const std::string& choice) {
    const double e = tuning_error(t, c, p, o);
    if (!best.prediction.empty() && !(e < error)) return false;
    error = e;
    best.prediction = std::move(p);
    best.choice = choice;
    return true;
  }
};

}  // namespace

gp::Coordinates interpolate(const std::vector<double>& t_s, const std::vector<gp::Coordinates>& c,
                            double t) {
  if (t <= t_s.front()) return c.front();
  if (t >= t_s.back()) return c.back();
  const auto j =
      static_cast<std::size_t>(std::lower_bound(t_s.begin(), t_s.end(), t) - t_s.begin());
  const double f = (t - t_s[j - 1]) / (t_s[j] - t_s[j - 1]);
  return c[j - 1] + f * (c[j] - c[j - 1]);
}

std::vector<BaselinePrediction> baseline_predictions(const std::vector<double>& t,
                                                     const std::vector<gp::Coordinates>& c,
                                                     const BaselineOptions& o) {
  if (t.size() != c.size() || t.size() < 3)
    throw std::invalid_argument("baselines: need matching series of >= 3 samples");
  for (std::size_t i = 1; i < t.size(); ++i)
    if (!(t[i] > t[i - 1])) throw std::invalid_argument("baselines: time must increase");
  if (o.axes < 1 || o.axes > kGpOutputs)
    throw std::invalid_argument("baselines: axes out of range");
  std::vector<BaselinePrediction> out;

  Series hold = c;
  for (auto& p : hold) p.tail(kGpOutputs - o.axes).setConstant(kNaN);
  out.push_back({"hold", "", 0, std::move(hold)});

  Choice line;
  for (int k = 2; k <= 10; ++k) {
    if (line.offer(t, c, o, linear(t, c, k, o), "k = " + std::to_string(k))) line.best.k = k;
  }
  line.best.name = "linear";
  out.push_back(std::move(line.best));
  if (o.hold_and_linear_only) return out;

  Choice filter;
  for (int e = -4; e <= 16; ++e) {
    const double q = std::pow(10.0, 0.25 * e);
    char text[48];
    std::snprintf(text, sizeof text, "q = %.3g mm^2/s^3", q);
    filter.offer(t, c, o, kalman(t, c, q, o), text);
  }
  filter.best.name = "kalman";
  out.push_back(std::move(filter.best));

  for (const bool cross : {false, true}) {
    Choice ar;
    for (double span_s : {0.5, 1.0, 1.5, 2.0}) {
      const int lags = std::max(1, static_cast<int>(std::lround(span_s / o.lag_step_s)));
      ar.offer(t, c, o, autoregression(t, c, lags, cross, o), "K = " + std::to_string(lags));
    }
    ar.best.name = cross ? "ar_xyz" : "ar";
    out.push_back(std::move(ar.best));
  }
  return out;
}

}  // namespace needle::codegen
