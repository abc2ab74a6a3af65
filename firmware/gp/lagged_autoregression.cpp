#include "firmware/gp/lagged_autoregression.hpp"

#include <cmath>

namespace needle::gp {
namespace {

// Rows closer than this are not added: above 40 Hz of bins they would only repeat each other.
constexpr double kMinRowSpacing_s = 0.025;

}  // namespace

double offset_at(const KnotMatrix& knots, int row, double h_s, double& rate_per_s) {
  constexpr double kStep = kAutoregressionKnotStep_s;
  constexpr int kLast = kAutoregressionKnots - 1;
  rate_per_s = std::nan("");
  if (!(h_s >= 0.0 && h_s <= kAutoregressionReach_s)) return std::nan("");
  int j = static_cast<int>(h_s / kStep);
  if (j >= kLast) j = kLast - 1;
  const double f = h_s / kStep - j;
  auto v = [&](int k) { return knots(row, k); };
  auto tangent = [&](int k) {  // per knot step
    if (k == 0) return v(1) - v(0);
    if (k == kLast) return v(kLast) - v(kLast - 1);
    return 0.5 * (v(k + 1) - v(k - 1));
  };
  const double p0 = v(j), p1 = v(j + 1), m0 = tangent(j), m1 = tangent(j + 1);
  const double f2 = f * f, f3 = f2 * f;
  rate_per_s = ((6 * f2 - 6 * f) * p0 + (3 * f2 - 4 * f + 1) * m0 + (-6 * f2 + 6 * f) * p1 +
                (3 * f2 - 2 * f) * m1) /
               kStep;
  return (2 * f3 - 3 * f2 + 1) * p0 + (f3 - 2 * f2 + f) * m0 + (-2 * f3 + 3 * f2) * p1 +
         (f3 - f2) * m1;
}

bool valid(const AutoregressionConfig& c) {
  return c.axis_lags >= 1 && c.axis_lags <= kMaxAxisLags && c.cross_lags >= 1 &&
         c.cross_lags <= kMaxCrossLags && c.lag_step_s >= 0.01 && c.lag_step_s <= 1.0 &&
         c.memory_s >= 1.0 && c.memory_s <= 3600.0 && c.relative_ridge >= 0.0 &&
         c.relative_ridge <= 1.0;
}

void LaggedAutoregression::configure(const AutoregressionConfig& config) {
  config_ = config;
  reset();
}

void LaggedAutoregression::reset() {
  for (AxisModel& m : axis_models_) m.reset(config_.axis_lags + 1);
  cross_model_.reset(kCrossAxes * config_.cross_lags + 1);
  last_anchor_s_ = -1e300;
}

bool LaggedAutoregression::lags(const WindowHistory& history, int age,
                                Eigen::Matrix<double, kGpOutputs, kMaxAxisLags>& out) const {
  const int max_lags =
      config_.axis_lags > config_.cross_lags ? config_.axis_lags : config_.cross_lags;
  const double s = history.stamp_s(age);
  int hint = age;
  Coordinates y;
  for (int k = 1; k <= max_lags; ++k) {
    if (!history.at(s - k * config_.lag_step_s, age, kGpOutputs, hint, y)) return false;
    for (int i = 0; i < kGpOutputs; ++i) out(i, k - 1) = y(i) - history.value(i, age);
  }
  return true;
}

void LaggedAutoregression::add_row(const WindowHistory& history, int age) {
  Eigen::Matrix<double, kGpOutputs, kMaxAxisLags> lag;
  if (!lags(history, age, lag)) return;  // not yet K L of history behind it
  const double s = history.stamp_s(age);
  // Targets: y(s + h_j) - y(s) from the complete bins newer than the anchor (ascending in time,
  // so the search hint walks from the oldest side: start at the anchor's own age).
  Eigen::Matrix<double, kGpOutputs, kAutoregressionKnots - 1> target;
  Coordinates y;
  for (int j = 1; j < kAutoregressionKnots; ++j) {
    int hint = age;
    if (!history.at(s + j * kAutoregressionKnotStep_s, 1, kGpOutputs, hint, y)) return;
    for (int i = 0; i < kGpOutputs; ++i) target(i, j - 1) = y(i) - history.value(i, age);
  }
  const double decay =
      last_anchor_s_ > -1e299 ? std::exp(-(s - last_anchor_s_) / config_.memory_s) : 1.0;
  for (int i = 0; i < kGpOutputs; ++i) {
    AxisModel::Inputs x = AxisModel::Inputs::Zero();
    x(0) = 1.0;
    x.segment(1, config_.axis_lags) = lag.row(i).head(config_.axis_lags).transpose();
    axis_models_[static_cast<std::size_t>(i)].add(x, target.row(i).transpose(), decay);
  }
  CrossModel::Inputs x = CrossModel::Inputs::Zero();
  CrossModel::Targets z;
  x(0) = 1.0;
  for (int a = 0; a < kCrossAxes; ++a) {
    x.segment(1 + a * config_.cross_lags, config_.cross_lags) =
        lag.row(a).head(config_.cross_lags).transpose();
    z.segment(a * (kAutoregressionKnots - 1), kAutoregressionKnots - 1) = target.row(a).transpose();
  }
  cross_model_.add(x, z, decay);
  last_anchor_s_ = s;
}

bool LaggedAutoregression::add_rows(const WindowHistory& history) {
  if (history.size() < 3) return false;
  const double newest_target_s = history.stamp_s(1);
  // The oldest complete bin not yet used, then towards the newest whose targets are known.
  int age = 1;
  while (age + 1 < history.size() && history.stamp_s(age + 1) > last_anchor_s_) ++age;
  bool added = false;
  for (; age >= 1; --age) {
    const double s = history.stamp_s(age);
    if (s + kAutoregressionReach_s > newest_target_s) break;
    if (s < last_anchor_s_ + kMinRowSpacing_s) continue;
    const long before = cross_model_.rows();
    add_row(history, age);
    added = added || cross_model_.rows() != before;
  }
  return added;
}

void LaggedAutoregression::refit() {
  for (AxisModel& m : axis_models_) m.refit(config_.relative_ridge);
  cross_model_.refit(config_.relative_ridge);
}

bool LaggedAutoregression::ready() const {
  return cross_model_.fitted() && cross_model_.rows() >= 3 * cross_model_.inputs() &&
         axis_models_[0].fitted() && axis_models_[0].rows() >= 3 * axis_models_[0].inputs();
}

void LaggedAutoregression::knot_offsets(const WindowHistory& history, KnotOffsets& out) const {
  out.axis.setZero();
  out.cross.setZero();
  out.axis_valid = false;
  out.cross_valid = false;
  Eigen::Matrix<double, kGpOutputs, kMaxAxisLags> lag;
  if (!ready() || history.size() < 2 || !lags(history, 0, lag)) return;
  for (int i = 0; i < kGpOutputs; ++i) {
    AxisModel::Inputs x = AxisModel::Inputs::Zero();
    x(0) = 1.0;
    x.segment(1, config_.axis_lags) = lag.row(i).head(config_.axis_lags).transpose();
    out.axis.row(i).tail(kAutoregressionKnots - 1) =
        axis_models_[static_cast<std::size_t>(i)].predict(x).transpose();
  }
  CrossModel::Inputs x = CrossModel::Inputs::Zero();
  x(0) = 1.0;
  for (int a = 0; a < kCrossAxes; ++a)
    x.segment(1 + a * config_.cross_lags, config_.cross_lags) =
        lag.row(a).head(config_.cross_lags).transpose();
  const CrossModel::Targets z = cross_model_.predict(x);
  for (int a = 0; a < kCrossAxes; ++a)
    out.cross.row(a).tail(kAutoregressionKnots - 1) =
        z.segment(a * (kAutoregressionKnots - 1), kAutoregressionKnots - 1).transpose();
  out.axis_valid = out.axis.allFinite();
  out.cross_valid = out.cross.allFinite();
}

}  // namespace needle::gp
