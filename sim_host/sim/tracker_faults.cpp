#include "sim_host/sim/tracker_faults.hpp"

#include <cmath>
#include <stdexcept>

namespace needle::sim {
namespace {

Eigen::Vector3d unit(const std::array<double, 3>& d) {
  const Eigen::Vector3d v(d[0], d[1], d[2]);
  return v / v.norm();
}

// 0 -> 1 raised cosine over [0, 1] (a smooth but fast step).
double smooth_step(double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  return 0.5 - 0.5 * std::cos(3.14159265358979323846 * x);
}

}  // namespace

const char* tracker_fault_name(TrackerFault::Kind kind) {
  switch (kind) {
    case TrackerFault::Kind::kOutlier:
      return "outlier";
    case TrackerFault::Kind::kOffset:
      return "offset";
    case TrackerFault::Kind::kFrozen:
      return "frozen";
    case TrackerFault::Kind::kTimeBackwards:
      return "time_backwards";
    case TrackerFault::Kind::kCough:
      return "cough";
  }
  return "unknown";
}

void check_tracker_fault(const TrackerFault& f) {
  if (!std::isfinite(f.start_s) || !(f.duration_s > 0.0) || !std::isfinite(f.duration_s))
    throw std::invalid_argument("tracker fault: start_s must be finite and duration_s > 0");
  if (!(f.magnitude_mm >= 0.0 && f.magnitude_mm <= 1000.0))
    throw std::invalid_argument("tracker fault: magnitude_mm must be in [0, 1000]");
  if (!(f.probability >= 0.0 && f.probability <= 1.0))
    throw std::invalid_argument("tracker fault: probability must be in [0, 1]");
  const Eigen::Vector3d d(f.direction[0], f.direction[1], f.direction[2]);
  if (!d.allFinite() || !(d.norm() > 0.0))
    throw std::invalid_argument("tracker fault: direction must be a non-zero vector");
  if (!(f.time_step_s > 0.0 && f.time_step_s <= 3600.0))
    throw std::invalid_argument("tracker fault: time_step_s must be in (0, 3600]");
  if (!(f.rise_s > 0.0) || (f.kind == TrackerFault::Kind::kCough && f.rise_s > f.duration_s))
    throw std::invalid_argument(
        "tracker fault: rise_s must be > 0 and (cough) not above duration_s");
}

Eigen::Vector3d cough_displacement_m(const std::vector<TrackerFault>& faults, double t_s) {
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  for (const TrackerFault& f : faults) {
    if (f.kind != TrackerFault::Kind::kCough) continue;
    const double up = smooth_step((t_s - f.start_s) / f.rise_s);
    const double down = smooth_step((t_s - f.start_s - f.duration_s) / f.rise_s);
    d += (up - down) * f.magnitude_mm * 1e-3 * unit(f.direction);
  }
  return d;
}

MeasurementFaults measurement_faults(const std::vector<TrackerFault>& faults, double t_s,
                                     std::mt19937_64& rng) {
  MeasurementFaults m;
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (const TrackerFault& f : faults) {
    if (!f.active(t_s)) continue;
    switch (f.kind) {
      case TrackerFault::Kind::kOutlier: {
        const bool hit = uniform(rng) < f.probability;
        Eigen::Vector3d dir(normal(rng), normal(rng), normal(rng));
        if (hit && dir.norm() > 0.0) {
          m.position_offset_m += f.magnitude_mm * 1e-3 * dir.normalized();
          m.outlier = true;
        }
        break;
      }
      case TrackerFault::Kind::kOffset:
        m.position_offset_m += f.magnitude_mm * 1e-3 * unit(f.direction);
        break;
      case TrackerFault::Kind::kFrozen:
        m.repeat_previous = true;
        break;
      case TrackerFault::Kind::kTimeBackwards:
        m.timestamp_shift_s -= f.time_step_s;
        break;
      case TrackerFault::Kind::kCough:
        break;  // true motion: in the truth
    }
  }
  return m;
}

}  // namespace needle::sim
