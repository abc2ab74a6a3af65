#pragma once
// Fits the six GPs' hyperparameters on the first `fit_s` seconds of a trace (the gp_fit
// command and gp_eval use this). Coordinates are taken relative to the trace's first pose, so
// the rotation coordinates stay small (see firmware/gp/pose_coordinates.hpp). A trace without
// angle columns fits x, y, z; the rotation axes get documented defaults marked "fitted": false.
#include <array>
#include <vector>

#include "codegen/gp/gp_parameter_file.hpp"
#include "codegen/gp/hyperparameter_fit.hpp"
#include "codegen/trace/trace.hpp"
#include "firmware/gp/pose_coordinates.hpp"

namespace needle::codegen {

struct TraceFitOptions {
  double fit_s = 60.0;
  double min_spacing_s = 0.050;
  int window_samples = kGpWindow;
  // Fit (and later predict) in breathing phase time (firmware/gp/breathing_phase_clock.hpp),
  // driven by the axis with the most motion, reference period = that axis's period guess.
  bool phase_clock = true;
  FitOptions fit;
};

struct TraceFit {
  GpParameterSet parameters;
  std::array<AxisFit, kGpOutputs> axes;  // entries of unfitted axes are empty
  gp::TrackedPose reference;             // the first pose of the trace
};

gp::TrackedPose trace_pose(const Trace& trace, std::size_t row);
// Coordinates of every row relative to `reference`.
std::vector<gp::Coordinates> trace_coordinates(const Trace& trace,
                                               const gp::TrackedPose& reference);

// Throws std::invalid_argument if the fit interval holds too little data.
TraceFit fit_trace(const Trace& trace, const TraceFitOptions& options);

}  // namespace needle::codegen
