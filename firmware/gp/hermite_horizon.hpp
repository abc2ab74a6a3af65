#pragma once
// The horizon from a few exact GP evaluations: the posterior mean and its analytic rate at knots
// on a fixed grid of GP input time (whole multiples of kKnotSpacing_s = 50 ms), cubic Hermite in
// between (mean and rate, C1).
//
// Why: the GP's cost is one kernel row (n_D exp()) per point and axis. On a fixed grid a knot
// stays a knot for the 30 cycles the horizon takes to pass it, so SlidingWindowGp keeps its
// kernel row (predict_at_knot(), exact through inserts and drops) and the knot costs two dot
// products per cycle; a new knot's row is computed once, when it enters the horizon.
// The error of cubic Hermite is h^4/384 max|f''''| for the mean and ~h^3/(72 sqrt 3) max|f''''|
// for the rate; for breathing (10 mm, harmonics to ~5 rad/s, |f''''| < 1e4 mm/s^4) with
// h = 50 ms that is < 1.7e-4 mm and < 1.1e-2 mm/s, far below the 0.1 mm tracker noise; the GP's
// posterior mean is smoother than that bound assumes: on noisy breathing the largest differences
// are ~3e-6 mm and ~2e-4 mm/s. tests/gp/test_hermite_horizon.cpp checks it against the exact
// evaluation.

namespace needle::gp {

inline constexpr double kKnotSpacing_s = 0.050;
// The horizon spans kHorizonSteps Ts = 150 ms of tracker time, i.e. up to 300 ms of GP input
// time with the phase clock's rate below 2 (breathing_phase_clock.hpp): at most 8 knots.
inline constexpr int kMaxHorizonKnots = 8;

// Mean and d mean / ds at consecutive grid knots, first at first_index * kKnotSpacing_s.
struct HorizonKnots {
  int count = 0;  // 0: the span needs more than kMaxHorizonKnots knots
  double first_index = 0.0;
  double mean[kMaxHorizonKnots] = {};
  double rate[kMaxHorizonKnots] = {};

  // The same double for the same knot in every call, so it can key a cache.
  double time_s(int j) const { return (first_index + j) * kKnotSpacing_s; }
};

// The fewest grid knots whose span holds [s_first, s_last] (s_first <= s_last, both finite); their
// mean and rate are left to the caller.
HorizonKnots knots_covering(double s_first, double s_last);

// The two grid knots of the interval holding s (finite): s in [time_s(0), time_s(1)).
HorizonKnots knot_interval(double s);

// Mean and d mean / ds at s inside the knots' span, by cubic Hermite on the interval holding s.
void interpolate_knots(const HorizonKnots& knots, double s, double& mean, double& rate);

}  // namespace needle::gp
