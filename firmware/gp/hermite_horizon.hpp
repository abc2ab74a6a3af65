#pragma once
// The horizon from a few exact GP evaluations: the posterior mean and its analytic rate at knots
// every kHorizonKnotStride points (25 ms), cubic Hermite in between (mean and rate, C1).
//
// Why: the GP's cost is one kernel row (n_D exp()) per point and axis; 7 knots instead of 31
// points cut predict_horizon() by ~4x. The error of cubic Hermite is h^4/384 max|f''''| for the
// mean and ~h^3/(72 sqrt 3) max|f''''| for the rate; for breathing (10 mm, harmonics to ~5 rad/s,
// |f''''| < 1e4 mm/s^4) with h = 25 ms that is < 1e-5 mm and < 3e-3 mm/s, far below the 0.1 mm
// tracker noise. tests/gp/test_hermite_horizon.cpp checks it against the exact evaluation.
#include "firmware/common/dimensions.hpp"
#include "firmware/gp/sliding_window_gp.hpp"

namespace needle::gp {

inline constexpr int kHorizonKnotStride = 5;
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
