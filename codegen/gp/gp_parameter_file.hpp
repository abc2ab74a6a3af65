#pragma once
// The GP parameter file the firmware configuration is loaded from: format "needle.gp_parameters",
// version 1, through codegen/param_file (checksummed). Payload:
//   {"kernel": "...sklearn convention...", "window_samples": 200, "min_spacing_s": 0.05,
//    "axes": [ {"name": "x_mm", "fitted": true, "signal_variance": .., "length_scale_s": ..,
//               "periodic_length_scale": .., "period_s": .., "noise_variance": .., "lml": ..}, x6
//               ],
//    "phase_clock": {"reference_period_s": 3.9, "reference_axis": "x_mm", "min_hysteresis": 0.3},
//    "source": {...free-form provenance...}}
// "phase_clock" is optional: absent, the GPs run on tracker time
// (firmware/gp/breathing_phase_clock.hpp). Axis order: x_mm, y_mm, z_mm, rx_deg, ry_deg, rz_deg
// (rotation vector relative to p_goal).
#include <array>
#include <nlohmann/json.hpp>
#include <string>

#include "firmware/common/dimensions.hpp"
#include "firmware/gp/motion_predictor.hpp"

namespace needle::codegen {

inline constexpr const char* kGpParameterFormat = "needle.gp_parameters";
inline constexpr int kGpParameterVersion = 1;

struct GpParameterSet {
  std::array<gp::QuasiPeriodicHyperparameters, kGpOutputs> axes;
  std::array<bool, kGpOutputs> fitted{};
  std::array<double, kGpOutputs> lml{};
  int window_samples = kGpWindow;
  double min_spacing_s = 0.050;
  gp::PhaseClockConfig phase_clock;  // reference_period_s = 0: disabled
  nlohmann::json source = nlohmann::json::object();
};

const char* gp_axis_name(int axis);  // x_mm ... rz_deg

nlohmann::json to_payload(const GpParameterSet& set);
// Validates every field (ranges and the firmware's own hyperparameter check); throws
// ParamFileError.
GpParameterSet from_payload(const nlohmann::json& payload);

void write_gp_parameters(const std::string& path, const GpParameterSet& set);
GpParameterSet read_gp_parameters(const std::string& path);
// Human-readable summary (written beside the parameter file as <path>.txt by gp_fit).
std::string gp_parameter_summary(const GpParameterSet& set);

// The firmware predictor's configuration for these parameters and goal pose.
gp::MotionPredictorConfig predictor_config(const GpParameterSet& set, const gp::TrackedPose& goal);

}  // namespace needle::codegen
