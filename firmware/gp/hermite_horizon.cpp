#include "firmware/gp/hermite_horizon.hpp"

#include <algorithm>
#include <cmath>

namespace needle::gp {

HorizonKnots knots_covering(double s_first, double s_last) {
  HorizonKnots knots;
  const double first = std::floor(s_first / kKnotSpacing_s);
  const double last = std::ceil(s_last / kKnotSpacing_s);
  const double count = last - first + 1.0;
  if (!(count >= 2.0 && count <= kMaxHorizonKnots)) return knots;  // NaN too
  knots.first_index = first;
  knots.count = static_cast<int>(count);
  return knots;
}

HorizonKnots knot_interval(double s) {
  HorizonKnots knots;
  knots.first_index = std::floor(s / kKnotSpacing_s);
  knots.count = 2;
  return knots;
}

void interpolate_knots(const HorizonKnots& knots, double s, double& mean, double& rate) {
  const double h = kKnotSpacing_s;
  const double position = s / h - knots.first_index;  // knot intervals from knot 0
  const int j = std::clamp(static_cast<int>(std::floor(position)), 0, knots.count - 2);
  const double u = position - j;
  const double u2 = u * u, u3 = u2 * u;
  const double m0 = knots.mean[j], m1 = knots.mean[j + 1];
  const double d0 = h * knots.rate[j], d1 = h * knots.rate[j + 1];
  mean = (2 * u3 - 3 * u2 + 1) * m0 + (u3 - 2 * u2 + u) * d0 + (-2 * u3 + 3 * u2) * m1 +
         (u3 - u2) * d1;
  rate = ((6 * u2 - 6 * u) * m0 + (3 * u2 - 4 * u + 1) * d0 + (-6 * u2 + 6 * u) * m1 +
          (3 * u2 - 2 * u) * d1) /
         h;
}

}  // namespace needle::gp
