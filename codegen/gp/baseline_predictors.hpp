#pragma once
// The simple predictors gp_eval compares the controller's predictor with, computed in the same
// run on the same samples. Each predicts the value at t_i + H from samples up to t_i only, and
// each has one tuning choice made on the fit interval only (t_i in [select_begin_s, fit_end_s - H],
// never on the scored samples):
//   hold    : the newest sample;
//   linear  : least-squares line through the last k samples, k = 2..10;
//   kalman  : constant-velocity Kalman filter (white-acceleration density q, measurement noise
//             from the data's second differences), q on a log grid;
//   ar      : least-squares autoregression per axis, y(t+H) - y(t) from y(t - j 100 ms) - y(t),
//             j = 1..K, plus a constant, refit at every sample on the last 60 s of samples whose
//             target is already known; K 100 ms in {0.5, 1, 1.5, 2} s;
//   ar_xyz  : the same with the other position axes' lags as inputs too.
// Coordinates as the controller's predictor sees them (gp::Coordinates); axes >= `axes` untouched.
#include <string>
#include <vector>

#include "firmware/gp/pose_coordinates.hpp"

namespace needle::codegen {

struct BaselineOptions {
  double horizon_s = 0.15;
  double select_begin_s = 20.0;  // tuning samples: t_i in [select_begin_s, fit_end_s - H]
  double fit_end_s = 60.0;
  double ar_window_s = 60.0;
  double lag_step_s = 0.1;
  int axes = 3;  // coordinates predicted (3: position-only traces)
  bool hold_and_linear_only = false;
};

struct BaselinePrediction {
  std::string name;
  std::string choice;                       // the tuning chosen, e.g. "K = 15"
  int k = 0;                                // linear: samples in the line
  std::vector<gp::Coordinates> prediction;  // per sample; NaN where the predictor has none yet
};

// Linear interpolation of coordinate series at t (clamped to the ends).
gp::Coordinates interpolate(const std::vector<double>& t_s, const std::vector<gp::Coordinates>& c,
                            double t);

// Throws std::invalid_argument if t_s is not increasing or sizes differ.
std::vector<BaselinePrediction> baseline_predictions(const std::vector<double>& t_s,
                                                     const std::vector<gp::Coordinates>& c,
                                                     const BaselineOptions& options);

}  // namespace needle::codegen
