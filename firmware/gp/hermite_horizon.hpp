#pragma once
// The horizon from a few exact GP evaluations: the posterior mean and its analytic rate at knots
// every kHorizonKnotStride points (50 ms), cubic Hermite in between (mean and rate, C1).
//
// Why: the GP's cost is one kernel row (n_D exp()) per point and axis; 4 knots instead of 31
// points cut predict_horizon() by ~7x. The error of cubic Hermite is h^4/384 max|f''''| for the
// mean and ~h^3/(72 sqrt 3) max|f''''| for the rate; for breathing (10 mm, harmonics to ~5 rad/s,
// |f''''| < 1e4 mm/s^4) with h = 50 ms that is < 1.7e-4 mm and < 1.1e-2 mm/s, far below the
// 0.1 mm tracker noise; the GP's posterior mean is smoother than that bound assumes: on noisy
// breathing the largest differences are 2.5e-6 mm and 1.5e-4 mm/s (7 knots 25 ms apart: 1.4e-7 mm
// and 1.9e-5 mm/s, for ~250 k more instructions per controller cycle on x86-64).
// tests/gp/test_hermite_horizon.cpp checks it against the exact evaluation.
#include "firmware/common/dimensions.hpp"
#include "firmware/gp/sliding_window_gp.hpp"

namespace needle::gp {

inline constexpr int kHorizonKnotStride = 10;
static_assert(kHorizonSteps % kHorizonKnotStride == 0, "the horizon must end on a knot");
inline constexpr int kHorizonKnots = kHorizonSteps / kHorizonKnotStride + 1;

// Which knots need the variance for a horizon variance mask (bit k = point k); requested points
// that are not knots are reported in `off_knot`.
std::uint32_t knot_variance_mask(std::uint32_t point_mask, std::uint32_t& off_knot);

// Fills out.mean / out.mean_rate at every horizon point (step_s apart) from `knots` (the first
// kHorizonKnots entries, kHorizonKnotStride * step_s apart); latent variance copied at the knots,
// NaN elsewhere.
void interpolate_horizon(const AxisPrediction& knots, double step_s, AxisPrediction& out);

}  // namespace needle::gp
