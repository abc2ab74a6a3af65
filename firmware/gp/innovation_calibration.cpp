#include "firmware/gp/innovation_calibration.hpp"

#include <algorithm>
#include <cmath>

namespace needle::gp {

bool InnovationCalibration::valid(const InnovationCalibrationConfig& config) {
  return std::isfinite(config.memory_s) && config.memory_s > 0.0 &&
         std::isfinite(config.max_scale) && config.max_scale >= 1.0 &&
         std::isfinite(config.max_z2) && config.max_z2 > 0.0 && std::isfinite(config.min_weight) &&
         config.min_weight >= 0.0;
}

bool InnovationCalibration::configure(const InnovationCalibrationConfig& config) {
  if (!valid(config)) return false;
  config_ = config;
  reset();
  return true;
}

void InnovationCalibration::reset() {
  have_previous_ = false;
  previous_t_s_ = 0.0;
  z2_sum_.setZero();
  weight_ = 0.0;
  sd_scale_.setOnes();
}

void InnovationCalibration::observe(double t_s, const Coordinates& innovation) {
  if (!std::isfinite(t_s) || !innovation.allFinite()) return;
  if (have_previous_ && !(t_s > previous_t_s_)) return;
  const double decay = have_previous_ ? std::exp(-(t_s - previous_t_s_) / config_.memory_s) : 0.0;
  z2_sum_ = decay * z2_sum_ + innovation.array().square().min(config_.max_z2).matrix();
  weight_ = decay * weight_ + 1.0;
  have_previous_ = true;
  previous_t_s_ = t_s;
  if (weight_ < config_.min_weight) return;
  sd_scale_ = (z2_sum_ / weight_).array().max(1.0).min(config_.max_scale).sqrt().matrix();
}

}  // namespace needle::gp
