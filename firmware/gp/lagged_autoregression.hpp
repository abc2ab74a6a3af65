#pragma once
// Direct least-squares autoregressions on the recent motion (the strongest simple predictors on
// real breathing, see README.md): for each knot h_j = j kAutoregressionKnotStep_s ahead,
//   y(s + h_j) - y(s) = c_j^T [1, y(s - k L) - y(s), k = 1..K]
// per axis with its own lags ("ar", all six axes), and for x, y, z with the lags of all three
// ("ar_xyz"). Rows are anchored at the windows' complete bins (every sample at 10 Hz, every
// >= 50 ms bin at higher rates, so the row rate follows the tracker up to 20 Hz and stays at
// 20 per second above), their lags and targets interpolated from the bins, and fitted with
// exponential forgetting (forgetting_least_squares.hpp). A prediction is anchored at the newest
// bin. Costs: add_rows() O(K^2) per row, refit() ~50 k multiply-adds, knot_offsets() O(K).
#include <Eigen/Core>

#include "firmware/gp/forgetting_least_squares.hpp"
#include "firmware/gp/window_history.hpp"

namespace needle::gp {

inline constexpr int kAutoregressionKnots = 8;  // h = 0, 50, ..., 350 ms
inline constexpr double kAutoregressionKnotStep_s = 0.05;
inline constexpr double kAutoregressionReach_s =
    (kAutoregressionKnots - 1) * kAutoregressionKnotStep_s;
inline constexpr int kMaxAxisLags = 20;
inline constexpr int kMaxCrossLags = 10;  // 15 measured worse on the real traces (README.md)
inline constexpr int kCrossAxes = 3;      // x, y, z
static_assert(kMaxCrossLags <= kMaxAxisLags, "lags() fills one matrix for both models");

struct AutoregressionConfig {
  bool enabled = false;
  int axis_lags = 20;       // K of "ar", <= kMaxAxisLags
  int cross_lags = 10;      // K of "ar_xyz", per axis, <= kMaxCrossLags
  double lag_step_s = 0.1;  // L
  double memory_s = 120.0;  // forgetting time constant (README.md: a plateau from 120 s on)
  double relative_ridge = 1e-6;
};

bool valid(const AutoregressionConfig& config);

// Offsets y(s_n + h_j) - y(s_n) at the knots (column j), from the newest bin s_n; rows are axes.
using KnotMatrix = Eigen::Matrix<double, kGpOutputs, kAutoregressionKnots>;
struct KnotOffsets {
  KnotMatrix axis = KnotMatrix::Zero();   // "ar", all axes
  KnotMatrix cross = KnotMatrix::Zero();  // "ar_xyz", rows 0..2 (the others zero)
  bool axis_valid = false;
  bool cross_valid = false;
};

// The offset at h_s in [0, kAutoregressionReach_s] from one row of knots (cubic Hermite, tangents
// by central differences, C1), and its rate d/dh in `rate_per_s`. NaN outside that range.
double offset_at(const KnotMatrix& knots, int row, double h_s, double& rate_per_s);

class LaggedAutoregression {
 public:
  void configure(const AutoregressionConfig& config);  // config must be valid()
  void reset();

  // Adds the rows of the complete bins whose targets (up to kAutoregressionReach_s ahead) are now
  // known. True if any was added (a refit is due).
  bool add_rows(const WindowHistory& history);
  void refit();
  bool ready() const;  // fitted, with at least three rows per coefficient

  // Anchored at the newest bin (history.stamp_s(0)); invalid parts while not ready().
  void knot_offsets(const WindowHistory& history, KnotOffsets& out) const;

 private:
  using AxisModel = ForgettingLeastSquares<kMaxAxisLags + 1, kAutoregressionKnots - 1>;
  using CrossModel =
      ForgettingLeastSquares<kCrossAxes * kMaxCrossLags + 1, kCrossAxes*(kAutoregressionKnots - 1)>;
  // Lags of every axis at anchor age `age`, as rows [axis][k] = y(s - k L) - y(s), as many as
  // the larger model needs. False if the history does not reach back that far.
  bool lags(const WindowHistory& history, int age,
            Eigen::Matrix<double, kGpOutputs, kMaxAxisLags>& out) const;
  void add_row(const WindowHistory& history, int age);

  AutoregressionConfig config_;
  std::array<AxisModel, kGpOutputs> axis_models_;
  CrossModel cross_model_;
  double last_anchor_s_ = -1e300;
};

}  // namespace needle::gp
