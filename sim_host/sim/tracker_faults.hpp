#pragma once
// Faults of the optical tracker (and one patient event), scheduled on the tracker's time stamps:
//   outlier        : with `probability` per sample, the measured position jumps by magnitude_mm
//                    in a random direction (a reflection fitted as the marker), one sample each;
//   offset         : every measured position is shifted by magnitude_mm along `direction`
//                    (a marker swap: another marker set fitted as the target);
//   frozen         : the gateway re-sends its last sample unchanged, same sequence number;
//   time_backwards : the time stamps are time_step_s earlier than the tracker clock;
//   cough          : the target itself moves by magnitude_mm along `direction`, rising over
//                    rise_s, held until start_s + duration_s, back over rise_s (truth and
//                    measurement both see it; it is no tracker error).
// Each acts on samples stamped in [start_s, start_s + duration_s) (cough: until it has fallen).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <random>
#include <vector>

namespace needle::sim {

struct TrackerFault {
  enum class Kind { kOutlier, kOffset, kFrozen, kTimeBackwards, kCough };
  Kind kind = Kind::kOutlier;
  double start_s = 0.0;
  double duration_s = 1.0;
  double magnitude_mm = 5.0;                 // outlier, offset, cough
  double probability = 1.0;                  // outlier: per sample in the window
  std::array<double, 3> direction{1, 0, 0};  // offset, cough (normalised when used)
  double time_step_s = 0.5;                  // time_backwards
  double rise_s = 0.3;                       // cough
  bool active(double t_s) const { return t_s >= start_s && t_s < start_s + duration_s; }
};

const char* tracker_fault_name(TrackerFault::Kind kind);
// Throws std::invalid_argument naming the problem (non-positive duration, zero direction, ...).
void check_tracker_fault(const TrackerFault& fault);

// The true displacement [m] all coughs add to the target at t_s.
Eigen::Vector3d cough_displacement_m(const std::vector<TrackerFault>& faults, double t_s);

// What the faults do to one measured sample stamped t_s.
struct MeasurementFaults {
  Eigen::Vector3d position_offset_m = Eigen::Vector3d::Zero();
  bool outlier = false;          // an outlier spike was added
  bool repeat_previous = false;  // frozen: the node re-sends its last sample
  double timestamp_shift_s = 0.0;
};
// Draws the outliers from `rng` (one draw per outlier fault active at t_s, whatever its outcome,
// so the pattern does not depend on the other faults).
MeasurementFaults measurement_faults(const std::vector<TrackerFault>& faults, double t_s,
                                     std::mt19937_64& rng);

}  // namespace needle::sim
