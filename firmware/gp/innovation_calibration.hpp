#pragma once
// Calibrates the GP's standardised innovations on the ones already seen. With frozen
// hyperparameters the one-step predictive sd is the model's, and on real breathing (drifting
// period, amplitude and baseline) the innovations of normal breaths are about twice as wide as
// it says: judged against 4 model sd, the supervisor held ~26 times in 40 s on one real trace
// (firmware/gp/README.md, "Innovation scale"), and the robot stood still while the target moved.
//
// The scale is the forgotten mean of z^2 over the accepted samples (time constant memory_s),
// each z^2 clipped at max_z2 so that a burst (a cough the gate let through) cannot inflate it,
// clamped to [1, max_scale]: the calibration only widens the model's sd, never narrows it, and
// by at most sqrt(max_scale). That bound is what keeps a 5 mm marker swap detectable with the
// largest noise a parameter file may hold (codegen/gp/gp_parameter_file.cpp). Per axis, O(1)
// per sample, fixed size, no heap.
#include "firmware/gp/pose_coordinates.hpp"

namespace needle::gp {

struct InnovationCalibrationConfig {
  double memory_s = 20.0;    // time constant of the forgetting
  double max_scale = 4.0;    // largest variance scale (sd widened by at most 2)
  double max_z2 = 16.0;      // largest z^2 one sample contributes
  double min_weight = 20.0;  // forgotten count of samples below which the scale is 1
};

class InnovationCalibration {
 public:
  // False for a non-finite setting, memory_s <= 0, max_scale < 1, max_z2 <= 0 or min_weight < 0.
  static bool valid(const InnovationCalibrationConfig& config);
  // False (and the calibration unchanged) if not valid().
  bool configure(const InnovationCalibrationConfig& config);
  // Forgets every innovation, keeps the configuration.
  void reset();

  // The model-standardised innovations of an accepted sample at tracker time t_s. Ignored if
  // t_s or an innovation is not finite, or t_s is not later than the previous one.
  void observe(double t_s, const Coordinates& innovation);

  // Factor on the model's sd per axis: sqrt of the clamped variance scale; 1 until min_weight
  // samples are known.
  const Coordinates& sd_scale() const { return sd_scale_; }
  double weight() const { return weight_; }  // forgotten count of observed samples

 private:
  InnovationCalibrationConfig config_;
  bool have_previous_ = false;
  double previous_t_s_ = 0.0;
  Coordinates z2_sum_ = Coordinates::Zero();  // forgotten sums at previous_t_s_
  double weight_ = 0.0;
  Coordinates sd_scale_ = Coordinates::Ones();
};

}  // namespace needle::gp
