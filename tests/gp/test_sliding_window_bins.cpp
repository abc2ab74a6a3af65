// Window bins against a dense GP on the raw samples. A bin of c samples at (nearly) one time with
// noise sn2 each carries the same likelihood as their mean with noise sn2 / c, so the posterior
// of the binned window must equal the exact posterior of all raw samples when each bin's samples
// are 1 us apart; with 60 Hz samples (bins 17 ms wide) it must stay close to it.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <vector>

#include "firmware/gp/sliding_window_gp.hpp"

namespace needle::gp {
namespace {

struct RawPosterior {
  double mean = 0.0;
  double latent_variance = 0.0;
};

// Exact GP on the raw samples; constant mean = the mean of the *bins* (the window's convention).
RawPosterior dense_posterior(const QuasiPeriodicKernel& k, const std::vector<double>& t,
                             const std::vector<double>& y, double window_mean, double t_star) {
  const int n = static_cast<int>(t.size());
  Eigen::MatrixXd matrix(n, n);
  Eigen::VectorXd centred(n), k_star(n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j)
      matrix(i, j) = k.value(t[i] - t[j]) + (i == j ? k.noise_variance() : 0.0);
    centred(i) = y[i] - window_mean;
    k_star(i) = k.value(t_star - t[i]);
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(matrix);
  RawPosterior out;
  out.mean = window_mean + k_star.dot(llt.solve(centred));
  out.latent_variance = k.value(0.0) - k_star.dot(llt.solve(k_star));
  return out;
}

struct Stream {
  std::vector<double> t, y;
};

// 60 bins 30 ms apart, 1-3 samples each, `spread_s` apart inside a bin.
Stream make_stream(double spread_s, std::mt19937& rng) {
  std::uniform_int_distribution<int> per_bin(1, 3);
  std::normal_distribution<double> noise(0.0, 0.1);
  Stream s;
  for (int b = 0; b < 60; ++b) {
    const int c = per_bin(rng);
    for (int j = 0; j < c; ++j) {
      const double t = 0.030 * b + spread_s * j;
      s.t.push_back(t);
      s.y.push_back(5.0 * std::sin(2.0 * M_PI * t / 4.0) + noise(rng));
    }
  }
  return s;
}

class BinnedWindow : public ::testing::Test {
 protected:
  void feed(const Stream& s) {
    ASSERT_EQ(gp->configure(h, kGpWindow, 0.029), WindowConfigError::kNone);
    for (std::size_t i = 0; i < s.t.size(); ++i) ASSERT_TRUE(gp->insert(s.t[i], s.y[i]).inserted);
  }
  QuasiPeriodicHyperparameters h{25.0, 12.0, 1.3, 4.0, 0.01};
  std::unique_ptr<SlidingWindowGp> gp = std::make_unique<SlidingWindowGp>();
};

TEST_F(BinnedWindow, CoincidentSamplesGiveTheExactPosteriorOfAllSamples) {
  std::mt19937 rng(5);
  const Stream s = make_stream(1e-6, rng);
  feed(s);
  ASSERT_EQ(gp->size(), 60) << "one entry per bin";
  int merged = 0;
  for (int i = 0; i < gp->size(); ++i) merged += gp->count(i) > 1 ? 1 : 0;
  ASSERT_GT(merged, 20);
  for (const double ahead_s : {0.0, 0.015, 0.15}) {
    const double t_star = s.t.back() + ahead_s;
    const RawPosterior exact = dense_posterior(gp->kernel(), s.t, s.y, gp->window_mean(), t_star);
    AxisPrediction p;
    gp->predict(t_star, 0.005, 1, variance_at(0), p);
    // The 1 us spread moves the kernel by ~1e-7 relative; the identity itself is exact.
    EXPECT_NEAR(p.mean(0), exact.mean, 1e-5) << ahead_s;
    EXPECT_NEAR(p.latent_variance(0), exact.latent_variance, 1e-6 * (1.0 + exact.latent_variance))
        << ahead_s;
  }
}

// Monte Carlo over 200 noisy 60 Hz streams (5 % dropouts, 2 s): error of the mean 15 ms after
// the newest sample against the noise-free signal, for the binned window, the exact GP on all
// raw samples, and the old decimation (first sample of each bin only).
TEST_F(BinnedWindow, SixtyHertzBinsAreAsAccurateAsAllSamplesAndBeatDecimation) {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.1);
  std::bernoulli_distribution dropped(0.05);
  const auto signal = [](double t) { return 5.0 * std::sin(2.0 * M_PI * t / 4.0 + 0.7); };
  double se_binned = 0.0, se_raw = 0.0, se_decimated = 0.0, var_binned = 0.0, var_decimated = 0.0;
  const int draws = 200;
  for (int d = 0; d < draws; ++d) {
    Stream s, first;
    for (int i = 0; i < 120; ++i) {
      const double t = i / 60.0;
      if (dropped(rng)) continue;
      s.t.push_back(t);
      s.y.push_back(signal(t) + noise(rng));
      if (first.t.empty() || t - first.t.back() >= 0.029) {
        first.t.push_back(t);
        first.y.push_back(s.y.back());
      }
    }
    feed(s);
    const double t_star = s.t.back() + 0.015;
    AxisPrediction p;
    gp->predict(t_star, 0.005, 1, variance_at(0), p);
    const RawPosterior raw = dense_posterior(gp->kernel(), s.t, s.y, gp->window_mean(), t_star);
    double mean_first = 0.0;
    for (double v : first.y) mean_first += v / first.y.size();
    const RawPosterior decimated =
        dense_posterior(gp->kernel(), first.t, first.y, mean_first, t_star);
    const double truth = signal(t_star);
    se_binned += std::pow(p.mean(0) - truth, 2) / draws;
    se_raw += std::pow(raw.mean - truth, 2) / draws;
    se_decimated += std::pow(decimated.mean - truth, 2) / draws;
    var_binned += p.latent_variance(0) / draws;
    var_decimated += decimated.latent_variance / draws;
  }
  const double rmse_binned = std::sqrt(se_binned), rmse_raw = std::sqrt(se_raw),
               rmse_decimated = std::sqrt(se_decimated);
  std::printf("RMSE 15 ms ahead [mm]: binned %.4f, all raw samples %.4f, decimated %.4f\n",
              rmse_binned, rmse_raw, rmse_decimated);
  EXPECT_LT(rmse_binned, 1.1 * rmse_raw);
  EXPECT_LT(rmse_binned, 0.9 * rmse_decimated);
  EXPECT_LT(var_binned, 0.8 * var_decimated) << "the posterior knows it has twice the data";
}

TEST_F(BinnedWindow, JoiningABinGivesTheInnovationOfTheMeanAgainstTheOtherBins) {
  std::mt19937 rng(3);
  Stream s = make_stream(1e-6, rng);
  // Finish with a bin of two: the second sample is a 1 mm surprise.
  const double t_bin = 0.030 * 60;
  s.t.push_back(t_bin);
  s.y.push_back(5.0 * std::sin(2.0 * M_PI * t_bin / 4.0));
  feed(s);
  // The other bins alone: a window without the last sample.
  auto others = std::make_unique<SlidingWindowGp>();
  ASSERT_EQ(others->configure(h, kGpWindow, 0.029), WindowConfigError::kNone);
  for (std::size_t i = 0; i + 1 < s.t.size(); ++i) others->insert(s.t[i], s.y[i]);
  AxisPrediction prior;
  others->predict(t_bin + 0.5e-6, 0.005, 1, variance_at(0), prior);
  const double y2 = s.y.back() + 1.0;
  const double bin_mean = 0.5 * (s.y.back() + y2);
  const InsertOutcome outcome = gp->insert(t_bin + 1e-6, y2);
  ASSERT_TRUE(outcome.inserted && outcome.has_innovation);
  EXPECT_EQ(gp->count(gp->size() - 1), 2);
  EXPECT_NEAR(outcome.residual, bin_mean - prior.mean(0), 1e-6);
  EXPECT_NEAR(outcome.innovation,
              outcome.residual / std::sqrt(prior.latent_variance(0) + h.noise_variance / 2), 1e-6);
  EXPECT_GT(outcome.innovation, 3.0) << "0.5 mm in the mean against 0.07 mm noise sd";
}

}  // namespace
}  // namespace needle::gp

namespace needle::gp {
namespace {

// insert() reuses the solve of a one-point prediction with variance made just before at the
// sample's own time (the outlier gate's) when the sample opens a bin: the window must end the
// same to the bit as without that prediction, with predictions at other times, bins that merge
// and drops in between.
TEST(SlidingWindowBins, AGatePredictionBeforeAnInsertChangesNothing) {
  auto plain = std::make_unique<SlidingWindowGp>();
  auto gated = std::make_unique<SlidingWindowGp>();
  const QuasiPeriodicHyperparameters h{30.0, 12.0, 1.3, 4.1, 0.02};
  ASSERT_EQ(plain->configure(h, 60, 0.05), WindowConfigError::kNone);
  ASSERT_EQ(gated->configure(h, 60, 0.05), WindowConfigError::kNone);
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.1);
  AxisPrediction scratch;
  double bin_first_s = -1.0;
  for (int k = 0; k < 900; ++k) {  // 15 s at 60 Hz: 60 bins fill in 3 s, then slide
    const double t = k / 60.0 + 0.002 * std::sin(1.3 * k);
    const double y = -10.0 * std::pow(std::cos(M_PI * t / 4.1), 4) + noise(rng);
    const bool opens_bin = k == 0 || t - bin_first_s >= 0.05;
    if (opens_bin) bin_first_s = t;
    if (k % 5 == 0) gated->predict(t - 0.01, kSamplePeriod_s, 1, variance_at(0), scratch);
    if (k % 7 != 0) gated->predict(t, kSamplePeriod_s, 1, variance_at(0), scratch);  // the gate
    // Every other bin, the last bin's drop is made after the gate: its solve is then stale.
    if (opens_bin && k % 2 == 0) {
      plain->trim();
      gated->trim();
    }
    const InsertOutcome a = plain->insert(t, y, t, OldestBin::kKeepUntilTrim);
    const InsertOutcome b = gated->insert(t, y, t, OldestBin::kKeepUntilTrim);
    ASSERT_TRUE(a.inserted && b.inserted);
    ASSERT_EQ(a.innovation, b.innovation) << k;
    ASSERT_EQ(plain->size(), gated->size());
    for (int i = 0; i < plain->size(); ++i) {
      for (int j = 0; j <= i; ++j)
        ASSERT_EQ(plain->factor().at(i, j), gated->factor().at(i, j)) << k << " " << i << " " << j;
    }
  }
  AxisPrediction a, b;
  plain->predict(16.0, kSamplePeriod_s, kHorizonPoints, kVarianceAllPoints, a);
  gated->predict(16.0, kSamplePeriod_s, kHorizonPoints, kVarianceAllPoints, b);
  EXPECT_EQ(a.mean, b.mean);
  EXPECT_EQ(a.latent_variance, b.latent_variance);
}

}  // namespace
}  // namespace needle::gp
