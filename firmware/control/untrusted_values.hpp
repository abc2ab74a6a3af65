#pragma once
// Reductions the supervisor's inputs are made with, so that NaN and Inf stay visible as
// untrusted instead of being masked to "certain" (0) on the way.
#include <cmath>
#include <limits>

namespace needle::control {

// Largest |v_i|; NaN if any element is NaN (Eigen's maxCoeff may skip it).
template <typename Vector>
double max_abs(const Vector& v) {
  double m = 0.0;
  for (int i = 0; i < v.size(); ++i) {
    const double a = std::fabs(v(i));
    if (std::isnan(a)) return a;  // and no later element replaces it
    if (a > m) m = a;
  }
  return m;
}

// Latent std from a variance: NaN for a non-finite or clearly negative variance (untrusted,
// never "certain"); round-off just below zero counts as zero.
inline double std_from_variance(double v) {
  if (!std::isfinite(v) || v < -1e-12) return std::numeric_limits<double>::quiet_NaN();
  return v > 0.0 ? std::sqrt(v) : 0.0;
}

}  // namespace needle::control
