// The oldest bin's drop moved out of insert() (OldestBin::kKeepUntilTrim, trim()) and spread
// over cycles by MotionPredictor::deferred_step(): the same posterior as dropping at once, a window
// never over n_D + 1 bins, and an exact factor however the two are interleaved.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "firmware/gp/motion_predictor.hpp"
#include "firmware/gp/sliding_window_gp.hpp"
#include "tests/gp/fresh_factorisation.hpp"

namespace needle::gp {
namespace {

constexpr int kWindow = 40;
constexpr double kSpacing_s = 0.050;
const QuasiPeriodicHyperparameters kHyper{30.0, 12.0, 1.3, 4.1, 0.02};

double breathing_mm(double t_s) { return -10.0 * std::pow(std::cos(M_PI * t_s / 4.1), 4); }

// 60 Hz with jitter: three samples per 50 ms bin, a new bin every third sample.
double sample_time_s(int k) { return k / 60.0 + 0.001 * std::sin(1.7 * k); }

void expect_same_posterior(const SlidingWindowGp& a, const SlidingWindowGp& b) {
  ASSERT_EQ(a.size(), b.size());
  const double t_first_s = a.time_s(a.size() - 1) + 0.01;
  AxisPrediction pa, pb;
  a.predict(t_first_s, 0.005, kHorizonPoints, kVarianceAllPoints, pa);
  b.predict(t_first_s, 0.005, kHorizonPoints, kVarianceAllPoints, pb);
  // The same arithmetic on the same stored bins: equal to the last bit.
  EXPECT_EQ(pa.mean, pb.mean);
  EXPECT_EQ(pa.mean_rate, pb.mean_rate);
  EXPECT_EQ(pa.latent_variance, pb.latent_variance);
  EXPECT_EQ(a.log_marginal_likelihood(), b.log_marginal_likelihood());
}

TEST(WindowTrim, KeepingTheOldestUntilTrimGivesTheSamePosteriorAsDroppingAtOnce) {
  auto now = std::make_unique<SlidingWindowGp>();
  auto kept = std::make_unique<SlidingWindowGp>();
  ASSERT_EQ(now->configure(kHyper, kWindow, kSpacing_s), WindowConfigError::kNone);
  ASSERT_EQ(kept->configure(kHyper, kWindow, kSpacing_s), WindowConfigError::kNone);
  int trims = 0, bins = 0;
  double bin_first_s = -1e9;
  for (int k = 0; k < 600; ++k) {
    const double t = sample_time_s(k);
    if (t - bin_first_s >= kSpacing_s) {  // the window policy: a sample opens a bin
      ++bins;
      bin_first_s = t;
    }
    const InsertOutcome a = now->insert(t, breathing_mm(t));
    const InsertOutcome b = kept->insert(t, breathing_mm(t), t, OldestBin::kKeepUntilTrim);
    ASSERT_TRUE(a.inserted && b.inserted) << k;
    EXPECT_EQ(a.innovation, b.innovation) << "the innovation is taken before any drop";
    EXPECT_LE(kept->size(), kWindow + 1);
    if (kept->trim()) ++trims;
    ASSERT_NO_FATAL_FAILURE(expect_same_posterior(*now, *kept));
  }
  EXPECT_EQ(now->size(), kWindow);
  EXPECT_GT(bins, 3 * kWindow);
  EXPECT_EQ(trims, bins - kWindow) << "every bin beyond the first n_D is trimmed once";
  EXPECT_FALSE(kept->trim()) << "a window at n_D has nothing to trim";
}

TEST(WindowTrim, WithoutTrimTheWindowHoldsOneExtraBinAndStaysExact) {
  auto gp = std::make_unique<SlidingWindowGp>();
  ASSERT_EQ(gp->configure(kHyper, kWindow, kSpacing_s), WindowConfigError::kNone);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.12);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int largest = 0;
  for (int k = 0; k < 5000; ++k) {
    const double t = sample_time_s(k);
    ASSERT_TRUE(gp->insert(t, breathing_mm(t) + noise(rng), t, OldestBin::kKeepUntilTrim).inserted);
    largest = std::max(largest, gp->size());
    if (unit(rng) < 0.3) gp->trim();  // a caller that trims only now and then
  }
  EXPECT_EQ(largest, kWindow + 1) << "a new bin on a window over n_D drops the oldest first";
  const FactorError e = compare_with_fresh_factorisation(*gp);
  EXPECT_LE(e.factor, 1e-9);
  EXPECT_LE(e.alpha, 1e-9);
}

MotionPredictorConfig predictor_config(bool deferred_work) {
  MotionPredictorConfig config;
  for (auto& h : config.axes) h = kHyper;
  config.window_samples = kWindow;
  config.min_spacing_s = kSpacing_s;
  config.deferred_work = deferred_work;
  return config;
}

Coordinates pose_at(double t_s) {
  const double b = breathing_mm(t_s);
  Coordinates c;
  c << b, 0.5 * b, 0.2 * b, 0.1 * std::sin(t_s), 0.05 * b, -0.02 * b;
  return c;
}

TEST(WindowTrim, TrimStepTakesOneAxisPerCallAndEndsAtTheSamePrediction) {
  auto at_once = std::make_unique<MotionPredictor>();
  auto stepped = std::make_unique<MotionPredictor>();
  ASSERT_TRUE(at_once->configure(predictor_config(false)).ok());
  ASSERT_TRUE(stepped->configure(predictor_config(true)).ok());
  int new_bins_on_a_full_window = 0;
  for (int k = 0; k < 400; ++k) {
    const double t = sample_time_s(k);
    ASSERT_EQ(at_once->add_coordinates(t, pose_at(t)), SampleVerdict::kAccepted);
    ASSERT_EQ(stepped->add_coordinates(t, pose_at(t)), SampleVerdict::kAccepted);
    EXPECT_EQ(at_once->last_innovation(), stepped->last_innovation());
    EXPECT_FALSE(at_once->deferred_step()) << "without deferred_work no axis is ever over n_D";
    int trimmed = 0;
    while (stepped->deferred_step()) {
      ++trimmed;
      // Axes are taken in order: the first `trimmed` are back at n_D, the others not yet.
      for (int i = 0; i < kGpOutputs; ++i)
        EXPECT_EQ(stepped->axis(i).size(), i < trimmed ? kWindow : kWindow + 1) << i;
    }
    ASSERT_TRUE(trimmed == 0 || trimmed == kGpOutputs) << trimmed;
    if (trimmed == kGpOutputs) ++new_bins_on_a_full_window;
  }
  EXPECT_GT(new_bins_on_a_full_window, 50);
  HorizonPrediction a, b;
  const double now_s = sample_time_s(400);
  at_once->predict_horizon(now_s, a, kVarianceAllPoints);
  stepped->predict_horizon(now_s, b, kVarianceAllPoints);
  EXPECT_EQ(a.mean, b.mean);
  EXPECT_EQ(a.mean_rate, b.mean_rate);
  EXPECT_EQ(a.latent_variance, b.latent_variance);
}

}  // namespace
}  // namespace needle::gp
