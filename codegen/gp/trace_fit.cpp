#include "codegen/gp/trace_fit.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace needle::codegen {

gp::TrackedPose trace_pose(const Trace& trace, std::size_t row) {
  gp::TrackedPose pose;
  for (int a = 0; a < 3; ++a) pose.position_mm(a) = trace.value(row, a);
  if (trace.has_angles)
    for (int a = 0; a < 3; ++a) pose.abc_deg(a) = trace.value(row, 3 + a);
  return pose;
}

std::vector<gp::Coordinates> trace_coordinates(const Trace& trace,
                                               const gp::TrackedPose& reference) {
  std::vector<gp::Coordinates> out;
  out.reserve(trace.size());
  for (std::size_t i = 0; i < trace.size(); ++i)
    out.push_back(gp::relative_coordinates(reference, trace_pose(trace, i)));
  return out;
}

TraceFit fit_trace(const Trace& trace, const TraceFitOptions& options) {
  if (trace.size() < 50)
    throw std::invalid_argument("trace has " + std::to_string(trace.size()) +
                                " samples: too few to fit");
  TraceFit result;
  result.reference = trace_pose(trace, 0);
  const std::vector<gp::Coordinates> coordinates = trace_coordinates(trace, result.reference);
  const double t_begin = trace.t_s.front();
  const double t_end = t_begin + options.fit_s;
  const int fitted_axes = trace.has_angles ? kGpOutputs : 3;

  std::vector<std::vector<double>> values(kGpOutputs);
  for (int a = 0; a < kGpOutputs; ++a) {
    for (std::size_t i = 0; i < trace.size() && trace.t_s[i] < t_end; ++i)
      values[static_cast<std::size_t>(a)].push_back(coordinates[i](a));
  }
  const std::vector<double> times(trace.t_s.begin(),
                                  trace.t_s.begin() + static_cast<long>(values[0].size()));

  // The axis with the most motion gives the fallback period guess.
  int main_axis = 0;
  double main_variance = -1.0;
  for (int a = 0; a < fitted_axes; ++a) {
    const auto& v = values[static_cast<std::size_t>(a)];
    double mean = 0.0, var = 0.0;
    for (double x : v) mean += x;
    mean /= static_cast<double>(v.size());
    for (double x : v) var += (x - mean) * (x - mean);
    if (var > main_variance) {
      main_variance = var;
      main_axis = a;
    }
  }
  const double lo = options.fit.bounds.lower.period_s;
  const double hi = options.fit.bounds.upper.period_s;
  const double main_period =
      estimate_period_s(times, values[static_cast<std::size_t>(main_axis)], t_begin, t_end, lo, hi);

  GpParameterSet& set = result.parameters;
  set.window_samples = options.window_samples;
  set.min_spacing_s = options.min_spacing_s;

  // The windows see phase time, exactly as the online predictor will (same clock, same samples).
  std::vector<double> fit_times = times;
  double s_begin = t_begin, s_end = t_end;
  if (options.phase_clock && main_period > 0.0) {
    gp::PhaseClockConfig clock_config;
    clock_config.reference_period_s = main_period;
    clock_config.reference_axis = main_axis;
    clock_config.min_hysteresis =
        5.0 * std::sqrt(estimate_noise_variance(values[static_cast<std::size_t>(main_axis)]));
    if (gp::validate(clock_config) == gp::PhaseClockConfigError::kNone) {
      set.phase_clock = clock_config;
      gp::BreathingPhaseClock clock;
      clock.configure(clock_config);
      for (std::size_t i = 0; i < fit_times.size(); ++i) {
        fit_times[i] = clock.observe(times[i], values[static_cast<std::size_t>(main_axis)][i]);
      }
      s_begin = fit_times.front();
      s_end = clock.phase_time(t_end);
    }
  }
  for (int a = 0; a < fitted_axes; ++a) {
    const auto& v = values[static_cast<std::size_t>(a)];
    const std::vector<FitSegment> segments = make_fit_segments(
        fit_times, v, s_begin, s_end, options.min_spacing_s, options.window_samples);
    if (segments.empty()) throw std::invalid_argument("fit interval too short for one window");
    double period = estimate_period_s(fit_times, v, s_begin, s_end, lo, hi);
    if (period <= 0.0) period = main_period;
    AxisFit fit = fit_axis(segments, period, estimate_noise_variance(v), options.fit);
    set.axes[static_cast<std::size_t>(a)] = fit.hyperparameters;
    set.fitted[static_cast<std::size_t>(a)] = true;
    set.lml[static_cast<std::size_t>(a)] = fit.lml;
    result.axes[static_cast<std::size_t>(a)] = std::move(fit);
  }
  for (int a = fitted_axes; a < kGpOutputs; ++a) {
    // No angle data: a weak prior (1 deg sd, breathing period of the main axis, 0.1 deg noise).
    const double p = set.axes[static_cast<std::size_t>(main_axis)].period_s;
    set.axes[static_cast<std::size_t>(a)] = {1.0, 12.0, 1.3, p, 0.01};
    set.fitted[static_cast<std::size_t>(a)] = false;
  }
  set.source = {{"fit_s", options.fit_s},
                {"samples", trace.size()},
                {"t_begin_s", t_begin},
                {"phase_clock", set.phase_clock.reference_period_s > 0.0}};
  return result;
}

}  // namespace needle::codegen
