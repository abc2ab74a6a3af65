// The sliding-window GP against scikit-learn (tests/data/gp_window_oracle.json, both cases, and
// gp_sklearn_oracle.json R_reference_fixed), to 1e-8 relative; the analytic d mean/dt also
// against central differences of the predictor's own mean.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "firmware/gp/sliding_window_gp.hpp"
#include "tests/support/test_data.hpp"

namespace needle::gp {
namespace {

constexpr double kRelativeTolerance = 1e-8;

void expect_relative(double actual, double expected, const char* what, int index) {
  EXPECT_LE(std::abs(actual - expected), kRelativeTolerance * std::abs(expected))
      << what << "[" << index << "]: " << actual << " vs oracle " << expected;
}

struct OracleCase {
  Eigen::VectorXd t_train, y_train, t_test, mean, dmean_dt, var_latent;
  double lml = 0.0;
};

QuasiPeriodicHyperparameters window_oracle_hyperparameters(const nlohmann::json& oracle) {
  const nlohmann::json& h = oracle["hyperparameters"];
  return {h["c"].get<double>(), h["l"].get<double>(), h["lp"].get<double>(), h["p"].get<double>(),
          h["sn2"].get<double>()};
}

OracleCase window_case(const nlohmann::json& c) {
  OracleCase out;
  out.t_train = test::to_vector(c["t_train"]);
  out.y_train = test::to_vector(c["y_train"]);
  out.t_test = test::to_vector(c["t_test"]);
  out.mean = test::to_vector(c["mean"]);
  out.dmean_dt = test::to_vector(c["dmean_dt"]);
  out.var_latent = test::to_vector(c["var_latent"]);
  out.lml = c["log_marginal_likelihood"].get<double>();
  return out;
}

// Feeds `warm_up` extra samples before the oracle's window, so the final window is reached
// through that many rank-1 drops of the oldest sample, then the oracle's samples.
void fill(SlidingWindowGp& gp, const OracleCase& c, int warm_up) {
  const double dt = c.t_train(1) - c.t_train(0);
  for (int i = warm_up; i > 0; --i) {
    const double t = c.t_train(0) - i * dt;
    ASSERT_TRUE(gp.insert(t, 3.0 * std::sin(t)).inserted);
  }
  for (Eigen::Index i = 0; i < c.t_train.size(); ++i)
    ASSERT_TRUE(gp.insert(c.t_train(i), c.y_train(i)).inserted);
  ASSERT_EQ(gp.size(), c.t_train.size());
}

void check_against(const SlidingWindowGp& gp, const OracleCase& c, bool check_variance) {
  const int points = static_cast<int>(c.t_test.size());
  ASSERT_LE(points, kHorizonPoints);
  const double step = c.t_test(1) - c.t_test(0);
  AxisPrediction p;
  gp.predict(c.t_test(0), step, points, kVarianceAllPoints, p);
  for (int k = 0; k < points; ++k) {
    expect_relative(p.mean(k), c.mean(k), "mean", k);
    expect_relative(p.mean_rate(k), c.dmean_dt(k), "dmean_dt", k);
    if (check_variance) expect_relative(p.latent_variance(k), c.var_latent(k), "var_latent", k);
  }
  expect_relative(gp.log_marginal_likelihood(), c.lml, "lml", 0);
}

class WindowOracle : public ::testing::TestWithParam<int> {};

TEST_P(WindowOracle, UniformAndDropoutCasesAgreeWithScikitLearn) {
  const nlohmann::json oracle = test::load_json("gp_window_oracle.json");
  ASSERT_FALSE(oracle.is_null());
  const QuasiPeriodicHyperparameters h = window_oracle_hyperparameters(oracle);
  for (const nlohmann::json& json_case : oracle["cases"]) {
    SCOPED_TRACE(json_case["name"].get<std::string>());
    const OracleCase c = window_case(json_case);
    auto gp = std::make_unique<SlidingWindowGp>();
    // Spacing 0: every oracle sample is kept (the oracle already decided the window).
    ASSERT_EQ(gp->configure(h, static_cast<int>(c.t_train.size()), 0.0), WindowConfigError::kNone);
    fill(*gp, c, GetParam());
    EXPECT_NEAR(gp->window_mean(), json_case["window_mean"].get<double>(), 1e-12);
    check_against(*gp, c, true);
  }
}

// 0: window filled directly; 57: reached through 57 drops of the oldest sample (rank-1 updates).
INSTANTIATE_TEST_SUITE_P(DirectAndSliding, WindowOracle, ::testing::Values(0, 57));

TEST(SklearnOracle, FixedRoundNumberReferenceAgrees) {
  const nlohmann::json oracle = test::load_json("gp_sklearn_oracle.json");
  ASSERT_FALSE(oracle.is_null());
  const nlohmann::json& r = oracle["R_reference_fixed"];
  const nlohmann::json& data = oracle["data"];
  QuasiPeriodicHyperparameters h{r["params"]["c"].get<double>(), r["params"]["l"].get<double>(),
                                 r["params"]["lp"].get<double>(), r["params"]["p"].get<double>(),
                                 r["params"]["sn2"].get<double>()};
  // scikit-learn ran with alpha = 1e-10 on the diagonal (gp_sklearn_oracle.py).
  h.noise_variance += 1e-10;
  OracleCase c;
  c.t_train = test::to_vector(data["t_window_rel"]);
  c.y_train = test::to_vector(data["y_window"]);  // already centred by the oracle
  c.t_test = test::to_vector(data["t_future_rel"]);
  c.mean = test::to_vector(r["mean"]);
  c.dmean_dt = test::to_vector(r["vel"]);
  const Eigen::VectorXd sd = test::to_vector(r["std_latent"]);
  c.var_latent = sd.array().square();
  c.lml = r["lml"].get<double>();
  auto gp = std::make_unique<SlidingWindowGp>();
  ASSERT_EQ(gp->configure(h, static_cast<int>(c.t_train.size()), 0.0), WindowConfigError::kNone);
  fill(*gp, c, 0);
  check_against(*gp, c, true);
}

TEST(SklearnOracle, MeanRateMatchesCentralDifferencesOfTheMean) {
  const nlohmann::json oracle = test::load_json("gp_window_oracle.json");
  ASSERT_FALSE(oracle.is_null());
  const OracleCase c = window_case(oracle["cases"][1]);
  auto gp = std::make_unique<SlidingWindowGp>();
  ASSERT_EQ(
      gp->configure(window_oracle_hyperparameters(oracle), static_cast<int>(c.t_train.size()), 0.0),
      WindowConfigError::kNone);
  fill(*gp, c, 0);
  const double h = 1e-5;
  AxisPrediction p, plus, minus;
  gp->predict(c.t_test(0), 0.005, kHorizonPoints, 0, p);
  gp->predict(c.t_test(0) + h, 0.005, kHorizonPoints, 0, plus);
  gp->predict(c.t_test(0) - h, 0.005, kHorizonPoints, 0, minus);
  for (int k = 0; k < kHorizonPoints; ++k) {
    const double central = (plus.mean(k) - minus.mean(k)) / (2.0 * h);
    EXPECT_NEAR(p.mean_rate(k), central, 1e-6 * (1.0 + std::abs(central))) << k;
    EXPECT_TRUE(std::isnan(p.latent_variance(k))) << "variance not requested at " << k;
  }
}

}  // namespace
}  // namespace needle::gp
