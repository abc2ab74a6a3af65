#include "codegen/gp/gp_evaluation.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "firmware/gp/motion_predictor.hpp"

namespace needle::codegen {
namespace {

constexpr int kMinK = 2;
constexpr int kMaxK = 10;
using Row = std::array<double, 6>;

double wrap_deg(double a) {
  double w = std::fmod(a + 180.0, 360.0);
  if (w <= 0.0) w += 360.0;
  return w - 180.0;
}

// Coordinates -> the trace's own columns (positions, KUKA A, B, C).
Row to_row(const gp::TrackedPose& reference, const gp::Coordinates& c, bool angles) {
  Row r{};
  const gp::TrackedPose pose = gp::pose_from_coordinates(reference, c);
  for (int a = 0; a < 3; ++a) r[static_cast<std::size_t>(a)] = pose.position_mm(a);
  if (angles)
    for (int a = 0; a < 3; ++a) r[static_cast<std::size_t>(3 + a)] = pose.abc_deg(a);
  return r;
}

// Linear interpolation of the reference trace at t; empty across gaps or outside.
class Reference {
 public:
  explicit Reference(const Trace& trace) : trace_(trace) {
    std::vector<double> d;
    for (std::size_t i = 1; i < trace.size(); ++i) d.push_back(trace.t_s[i] - trace.t_s[i - 1]);
    if (d.empty()) throw std::invalid_argument("reference trace has fewer than two samples");
    std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
    max_interval_s_ = 2.5 * d[d.size() / 2];
  }
  std::optional<Row> at(double t) const {
    const auto it = std::lower_bound(trace_.t_s.begin(), trace_.t_s.end(), t);
    if (it == trace_.t_s.end()) return std::nullopt;
    const auto j = static_cast<std::size_t>(it - trace_.t_s.begin());
    Row r{};
    if (*it == t) {
      for (int a = 0; a < trace_.axis_count(); ++a) r[static_cast<std::size_t>(a)] = trace_.value(j, a);
      return r;
    }
    if (j == 0) return std::nullopt;
    const double t0 = trace_.t_s[j - 1];
    const double t1 = trace_.t_s[j];
    if (t1 - t0 > max_interval_s_) return std::nullopt;
    const double f = (t - t0) / (t1 - t0);
    for (int a = 0; a < trace_.axis_count(); ++a) {
      const double v0 = trace_.value(j - 1, a);
      const double v1 = trace_.value(j, a);
      r[static_cast<std::size_t>(a)] = a < 3 ? v0 + f * (v1 - v0) : wrap_deg(v0 + f * wrap_deg(v1 - v0));
    }
    return r;
  }

 private:
  const Trace& trace_;
  double max_interval_s_ = 0.0;
};

struct Accumulator {
  std::array<double, 6> sum_squares{};
  std::array<double, 6> max{};
  long count = 0;
  void add(const Row& predicted, const Row& reference, int axes) {
    for (int a = 0; a < axes; ++a) {
      const auto i = static_cast<std::size_t>(a);
      const double e = a < 3 ? predicted[i] - reference[i] : wrap_deg(predicted[i] - reference[i]);
      sum_squares[i] += e * e;
      max[i] = std::max(max[i], std::abs(e));
    }
    ++count;
  }
  PredictorScore score(int axes) const {
    PredictorScore s;
    for (int a = 0; a < axes; ++a) {
      const auto i = static_cast<std::size_t>(a);
      s.axes.push_back({count > 0 ? std::sqrt(sum_squares[i] / static_cast<double>(count)) : 0.0, max[i], count});
    }
    return s;
  }
};

// Least-squares line through the last k samples, evaluated at t_target.
gp::Coordinates linear_extrapolation(const Trace& trace, const std::vector<gp::Coordinates>& c, std::size_t last, int k,
                                     double t_target) {
  const std::size_t first = last + 1 - static_cast<std::size_t>(k);
  double t_mean = 0.0;
  gp::Coordinates y_mean = gp::Coordinates::Zero();
  for (std::size_t i = first; i <= last; ++i) {
    t_mean += trace.t_s[i];
    y_mean += c[i];
  }
  t_mean /= k;
  y_mean /= k;
  double stt = 0.0;
  gp::Coordinates sty = gp::Coordinates::Zero();
  for (std::size_t i = first; i <= last; ++i) {
    const double dt = trace.t_s[i] - t_mean;
    stt += dt * dt;
    sty += dt * (c[i] - y_mean);
  }
  return y_mean + (sty / stt) * (t_target - t_mean);
}

}  // namespace

EvalResult evaluate(const Trace& trace, const Trace* truth, const EvalOptions& options) {
  if (trace.size() < 100) throw std::invalid_argument("trace too short to evaluate");
  if (truth != nullptr && truth->has_angles != trace.has_angles) {
    throw std::invalid_argument("truth trace must have the same columns as the trace");
  }
  if (!(options.horizon_ms >= 0.0) || options.horizon_ms > 10000.0) throw std::invalid_argument("horizon must be in [0, 10000] ms");
  EvalResult result;
  result.horizon_ms = options.horizon_ms;
  result.against_truth = truth != nullptr;
  const int axes = trace.axis_count();
  for (int a = 0; a < axes; ++a) result.axis_names.emplace_back(Trace::axis_name(a));

  const gp::TrackedPose reference = trace_pose(trace, 0);
  if (options.parameters) {
    result.parameters = *options.parameters;
    result.score_begin_s = trace.t_s.front();
  } else {
    result.fit = fit_trace(trace, options.fit);
    result.parameters = result.fit->parameters;
    result.score_begin_s = trace.t_s.front() + options.fit.fit_s;
  }
  gp::MotionPredictorConfig config = predictor_config(result.parameters, reference);
  config.max_offset_mm = 1e4;
  config.max_rotation_deg = 90.0;
  auto predictor = std::make_unique<gp::MotionPredictor>();
  const gp::PredictorConfigResult configured = predictor->configure(config);
  if (!configured.ok()) throw std::invalid_argument("GP parameters rejected by the firmware predictor");
  auto horizon = std::make_unique<gp::HorizonPrediction>();

  const std::vector<gp::Coordinates> coordinates = trace_coordinates(trace, reference);
  const Reference scoring(truth != nullptr ? *truth : trace);
  const double h_s = options.horizon_ms * 1e-3;
  Accumulator gp_acc, hold_acc;
  std::array<Accumulator, kMaxK + 1> linear_acc;
  double cycle_us = 0.0;
  long cycles = 0;
  for (std::size_t i = 0; i < trace.size(); ++i) {
    const double t = trace.t_s[i];
    const auto start = std::chrono::steady_clock::now();
    predictor->add_coordinates(t, coordinates[i]);
    predictor->predict_horizon(t + h_s, *horizon);
    const auto stop = std::chrono::steady_clock::now();
    if (!predictor->ready()) continue;
    cycle_us += std::chrono::duration<double, std::micro>(stop - start).count();
    ++cycles;
    if (t < result.score_begin_s || i + 1 < static_cast<std::size_t>(kMaxK)) continue;
    const std::optional<Row> target = scoring.at(t + h_s);
    if (!target) continue;
    gp_acc.add(to_row(reference, horizon->mean.col(0), trace.has_angles), *target, axes);
    hold_acc.add(to_row(reference, coordinates[i], trace.has_angles), *target, axes);
    for (int k = kMinK; k <= kMaxK; ++k) {
      linear_acc[static_cast<std::size_t>(k)].add(
          to_row(reference, linear_extrapolation(trace, coordinates, i, k, t + h_s), trace.has_angles), *target, axes);
    }
  }
  if (gp_acc.count == 0) throw std::invalid_argument("no sample could be scored (trace shorter than fit + horizon?)");
  result.gp = gp_acc.score(axes);
  result.hold = hold_acc.score(axes);
  double best = 1e300;
  for (int k = kMinK; k <= kMaxK; ++k) {
    PredictorScore s = linear_acc[static_cast<std::size_t>(k)].score(axes);
    s.k = k;
    double position_rmse = 0.0;  // k chosen on the position axes (mm)
    for (int a = 0; a < 3; ++a) position_rmse += s.axes[static_cast<std::size_t>(a)].rmse / 3.0;
    if (position_rmse < best) {
      best = position_rmse;
      result.linear = s;
    }
    result.linear_by_k.push_back(s);
  }
  result.gp_cycle_us_mean = cycles > 0 ? cycle_us / static_cast<double>(cycles) : 0.0;
  return result;
}

nlohmann::json to_json(const EvalResult& r) {
  auto scores = [&](const PredictorScore& s) {
    nlohmann::json j = nlohmann::json::object();
    for (std::size_t a = 0; a < s.axes.size(); ++a) j[r.axis_names[a]] = {{"rmse", s.axes[a].rmse}, {"max", s.axes[a].max}};
    return j;
  };
  nlohmann::json linear = scores(r.linear);
  linear["k"] = r.linear.k;
  return {{"horizon_ms", r.horizon_ms},
          {"predictors", {{"gp", scores(r.gp)}, {"hold", scores(r.hold)}, {"linear", linear}}},
          {"gp_cycle_us_mean", r.gp_cycle_us_mean}};
}

std::string to_table(const EvalResult& r) {
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof line, "%.0f ms ahead, scored against the %s from t = %.1f s, %ld samples\n", r.horizon_ms,
                r.against_truth ? "noise-free truth" : "measurements", r.score_begin_s, r.gp.axes.empty() ? 0L : r.gp.axes[0].count);
  out << line;
  std::snprintf(line, sizeof line, "%-7s %12s %12s %12s %12s %12s %12s %8s\n", "axis", "gp rmse", "gp max", "hold rmse",
                "hold max", "linear rmse", "linear max", "gp/lin");
  out << line;
  for (std::size_t a = 0; a < r.axis_names.size(); ++a) {
    std::snprintf(line, sizeof line, "%-7s %12.4f %12.4f %12.4f %12.4f %12.4f %12.4f %8.3f\n", r.axis_names[a].c_str(),
                  r.gp.axes[a].rmse, r.gp.axes[a].max, r.hold.axes[a].rmse, r.hold.axes[a].max, r.linear.axes[a].rmse,
                  r.linear.axes[a].max, r.gp.axes[a].rmse / r.linear.axes[a].rmse);
    out << line;
  }
  std::snprintf(line, sizeof line, "linear extrapolation: best k = %d (of 2..10); GP cycle (add + 31-point horizon, 6 axes): %.1f us mean\n",
                r.linear.k, r.gp_cycle_us_mean);
  out << line;
  return out.str();
}

}  // namespace needle::codegen
