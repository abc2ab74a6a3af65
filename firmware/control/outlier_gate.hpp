#pragma once
// Innovation gate in front of the GP windows: a tracker sample whose position lies too many
// predictive standard deviations from the GP's prediction at its own time stamp is an outlier (a
// reflection fitted as the marker, a marker swap) and must not enter the window: once inside, it
// would bend every prediction for the window's length (>= 6 s). The predictive std includes the
// noise variance and grows with the gap since the last sample, so after an occlusion the gate
// opens by itself; a real sudden motion (a cough) is gated too, and the supervisor holds on the
// strikes it gives.
#include "firmware/gp/motion_predictor.hpp"
#include "firmware/gp/sliding_window_gp.hpp"

namespace needle::control {

class OutlierGate {
 public:
  // Largest |y - mean| / (sd_scale sqrt(latent variance + noise variance)) over the position
  // axes x, y, z of `coordinates` (relative to p_goal) at tracker time t_s; 0 while the window
  // is not full. sd_scale (>= 1 per axis) widens the model's sd by the innovations seen so far.
  double position_residual_sigma(const gp::MotionPredictor& predictor, double t_s,
                                 const gp::Coordinates& coordinates,
                                 const gp::Coordinates& sd_scale);

 private:
  gp::AxisPrediction scratch_{};  // one point used; static storage in the controller
};

}  // namespace needle::control
