#include "firmware/gp/hermite_horizon.hpp"

#include <limits>

namespace needle::gp {

std::uint32_t knot_variance_mask(std::uint32_t point_mask, std::uint32_t& off_knot) {
  std::uint32_t knots = 0;
  off_knot = 0;
  for (int k = 0; k < kHorizonPoints; ++k) {
    if ((point_mask & variance_at(k)) == 0) continue;
    if (k % kHorizonKnotStride == 0)
      knots |= variance_at(k / kHorizonKnotStride);
    else
      off_knot |= variance_at(k);
  }
  return knots;
}

void interpolate_horizon(const AxisPrediction& knots, double step_s, AxisPrediction& out) {
  const double h = kHorizonKnotStride * step_s;
  out.latent_variance.setConstant(std::numeric_limits<double>::quiet_NaN());
  for (int j = 0; j + 1 < kHorizonKnots; ++j) {
    const double m0 = knots.mean(j), m1 = knots.mean(j + 1);
    const double d0 = h * knots.mean_rate(j), d1 = h * knots.mean_rate(j + 1);
    for (int r = 0; r < kHorizonKnotStride; ++r) {
      const double s = static_cast<double>(r) / kHorizonKnotStride;
      const double s2 = s * s, s3 = s2 * s;
      const int k = j * kHorizonKnotStride + r;
      out.mean(k) = (2 * s3 - 3 * s2 + 1) * m0 + (s3 - 2 * s2 + s) * d0 + (-2 * s3 + 3 * s2) * m1 +
                    (s3 - s2) * d1;
      out.mean_rate(k) = ((6 * s2 - 6 * s) * m0 + (3 * s2 - 4 * s + 1) * d0 +
                          (-6 * s2 + 6 * s) * m1 + (3 * s2 - 2 * s) * d1) /
                         h;
    }
  }
  for (int j = 0; j < kHorizonKnots; ++j) {
    const int k = j * kHorizonKnotStride;
    if (j + 1 == kHorizonKnots) {  // the last point is the last knot itself
      out.mean(k) = knots.mean(j);
      out.mean_rate(k) = knots.mean_rate(j);
    }
    out.latent_variance(k) = knots.latent_variance(j);
  }
}

}  // namespace needle::gp
