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

namespace {

// Each axis's coordinates over the fit interval [t_begin, t_end), and their times.
struct FitInterval {
  std::vector<std::vector<double>> values;
  std::vector<double> times;
};

FitInterval fit_interval(const Trace& trace, const std::vector<gp::Coordinates>& coordinates,
                         double t_end) {
  FitInterval in;
  in.values.resize(kGpOutputs);
  for (int a = 0; a < kGpOutputs; ++a) {
    for (std::size_t i = 0; i < trace.size() && trace.t_s[i] < t_end; ++i)
      in.values[static_cast<std::size_t>(a)].push_back(coordinates[i](a));
  }
  in.times.assign(trace.t_s.begin(), trace.t_s.begin() + static_cast<long>(in.values[0].size()));
  return in;
}

// The axis with the most motion: it gives the fallback period guess and drives the phase clock.
int most_moving_axis(const FitInterval& in, int fitted_axes) {
  int main_axis = 0;
  double main_variance = -1.0;
  for (int a = 0; a < fitted_axes; ++a) {
    const auto& v = in.values[static_cast<std::size_t>(a)];
    double mean = 0.0, var = 0.0;
    for (double x : v) mean += x;
    mean /= static_cast<double>(v.size());
    for (double x : v) var += (x - mean) * (x - mean);
    if (var > main_variance) {
      main_variance = var;
      main_axis = a;
    }
  }
  return main_axis;
}

// The fit's time axis and interval: tracker time, or phase time when a phase clock is set up.
struct FitTimes {
  std::vector<double> times;
  double begin = 0.0, end = 0.0;
};

// The windows see phase time, exactly as the online predictor will (same clock, same samples).
FitTimes phase_times(const FitInterval& in, const TraceFitOptions& options, int main_axis,
                     double main_period, double t_begin, double t_end, GpParameterSet& set) {
  FitTimes fit{in.times, t_begin, t_end};
  if (!options.phase_clock || !(main_period > 0.0)) return fit;
  const std::vector<double>& main_values = in.values[static_cast<std::size_t>(main_axis)];
  gp::PhaseClockConfig clock_config;
  clock_config.reference_period_s = main_period;
  clock_config.reference_axis = main_axis;
  clock_config.min_hysteresis = 5.0 * std::sqrt(estimate_noise_variance(main_values));
  if (gp::validate(clock_config) != gp::PhaseClockConfigError::kNone) return fit;
  set.phase_clock = clock_config;
  gp::BreathingPhaseClock clock;
  clock.configure(clock_config);
  for (std::size_t i = 0; i < fit.times.size(); ++i)
    fit.times[i] = clock.observe(in.times[i], main_values[i]);
  fit.begin = fit.times.front();
  fit.end = clock.phase_time(t_end);
  return fit;
}

}  // namespace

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
  const FitInterval in = fit_interval(trace, coordinates, t_end);
  const int main_axis = most_moving_axis(in, fitted_axes);
  const double lo = options.fit.bounds.lower.period_s;
  const double hi = options.fit.bounds.upper.period_s;
  const double main_period = estimate_period_s(
      in.times, in.values[static_cast<std::size_t>(main_axis)], t_begin, t_end, lo, hi);

  GpParameterSet& set = result.parameters;
  set.window_samples = options.window_samples;
  set.min_spacing_s = options.min_spacing_s;
  const FitTimes fit_times = phase_times(in, options, main_axis, main_period, t_begin, t_end, set);
  for (int a = 0; a < fitted_axes; ++a) {
    const auto& v = in.values[static_cast<std::size_t>(a)];
    const std::vector<FitSegment> segments =
        make_fit_segments(fit_times.times, v, fit_times.begin, fit_times.end, options.min_spacing_s,
                          options.window_samples);
    if (segments.empty()) throw std::invalid_argument("fit interval too short for one window");
    double period = estimate_period_s(fit_times.times, v, fit_times.begin, fit_times.end, lo, hi);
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
