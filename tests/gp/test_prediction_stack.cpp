// The autoregressions and the stack that combines them with the GPs (lagged_autoregression.hpp,
// prediction_stack.hpp, forgetting_least_squares.hpp), against analytic answers: weighted least
// squares solved densely, a sinusoid's exact linear recurrence, inverse-variance weights for
// independent errors, and the deferred schedule against doing everything at once.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <memory>
#include <random>

#include "firmware/gp/forgetting_least_squares.hpp"
#include "firmware/gp/lagged_autoregression.hpp"
#include "firmware/gp/motion_predictor.hpp"
#include "firmware/gp/prediction_stack.hpp"

namespace needle::gp {
namespace {

const QuasiPeriodicHyperparameters kHyper{30.0, 12.0, 1.3, 4.0, 0.02};
constexpr double kOmega = 2.0 * M_PI / 4.0;  // a 4 s breath

TEST(ForgettingLeastSquares, EqualsWeightedLeastSquaresSolvedDensely) {
  constexpr int kInputs = 5;
  auto ls = std::make_unique<ForgettingLeastSquares<8, 2>>();
  ls->reset(kInputs);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  const int rows = 60;
  Eigen::MatrixXd x(rows, kInputs), z(rows, 2);
  Eigen::VectorXd weight(rows);
  double w = 1.0;
  for (int r = rows - 1; r >= 0; --r) {  // weights as the decays accumulate, newest last
    weight(r) = w;
    w *= 0.97;
  }
  for (int r = 0; r < rows; ++r) {
    ForgettingLeastSquares<8, 2>::Inputs xr = ForgettingLeastSquares<8, 2>::Inputs::Zero();
    for (int i = 0; i < kInputs; ++i) xr(i) = x(r, i) = n(rng);
    z(r, 0) = n(rng);
    z(r, 1) = 2.0 * x(r, 0) - x(r, 3) + 0.1 * n(rng);
    ls->add(xr, z.row(r).transpose(), r == 0 ? 1.0 : 0.97);
  }
  ASSERT_TRUE(ls->refit(0.0));
  const Eigen::MatrixXd sw = weight.cwiseSqrt().asDiagonal() * x;
  const Eigen::MatrixXd expected =
      (sw.transpose() * sw).ldlt().solve(x.transpose() * weight.asDiagonal() * z);
  ForgettingLeastSquares<8, 2>::Inputs probe = ForgettingLeastSquares<8, 2>::Inputs::Zero();
  for (int i = 0; i < kInputs; ++i) {
    probe.setZero();
    probe(i) = 1.0;
    const auto c = ls->predict(probe);
    EXPECT_NEAR(c(0), expected(i, 0), 1e-12) << i;
    EXPECT_NEAR(c(1), expected(i, 1), 1e-12) << i;
  }
  auto empty = std::make_unique<ForgettingLeastSquares<8, 2>>();
  empty->reset(kInputs);
  EXPECT_FALSE(empty->refit(1e-6)) << "nothing added: no fit";
  EXPECT_FALSE(empty->fitted());
}

TEST(KnotOffsets, HermiteThroughTheKnotsIsExactForQuadraticsInsideAndItsRateIsTheDerivative) {
  KnotMatrix knots;
  auto f = [](double h) { return 3.0 * h - 7.0 * h * h; };
  for (int j = 0; j < kAutoregressionKnots; ++j) knots(0, j) = f(j * kAutoregressionKnotStep_s);
  double rate = 0.0;
  for (int j = 0; j < kAutoregressionKnots; ++j)
    EXPECT_NEAR(offset_at(knots, 0, j * kAutoregressionKnotStep_s, rate), knots(0, j), 1e-15);
  for (double h = 0.05; h <= 0.30; h += 0.0125) {  // inner intervals: central tangents exact
    EXPECT_NEAR(offset_at(knots, 0, h, rate), f(h), 1e-12) << h;
    EXPECT_NEAR(rate, 3.0 - 14.0 * h, 1e-10) << h;
  }
  EXPECT_TRUE(std::isnan(offset_at(knots, 0, -1e-3, rate)));
  EXPECT_TRUE(std::isnan(offset_at(knots, 0, kAutoregressionReach_s + 1e-3, rate)));
}

// Six windows fed with the same samples (as MotionPredictor feeds them).
struct Windows {
  std::array<SlidingWindowGp, kGpOutputs> axes;
  explicit Windows(double spacing_s) {
    for (auto& a : axes)
      EXPECT_EQ(a.configure(kHyper, kGpWindow, spacing_s), WindowConfigError::kNone);
  }
  void add(double t, const Coordinates& c) {
    for (int i = 0; i < kGpOutputs; ++i) axes[static_cast<std::size_t>(i)].insert(t, c(i));
  }
};

Coordinates sinusoids(double t) {
  Coordinates c;
  for (int i = 0; i < kGpOutputs; ++i) c(i) = (1.0 + i) * std::sin(kOmega * t + 0.4 * i) + 0.3 * i;
  return c;
}

TEST(LaggedAutoregression, PredictsASinusoidExactlyAtTheKnotsTheSamplesHit) {
  // A sinusoid obeys y(t + h) = a y(t) + b y(t - L) exactly, so both models recover it; at 10 Hz
  // with samples on the 100 ms grid the lags and the even knots' targets are samples.
  auto w = std::make_unique<Windows>(0.05);
  auto ar = std::make_unique<LaggedAutoregression>();
  AutoregressionConfig config;
  config.enabled = true;
  config.relative_ridge = 1e-12;  // the lags of a sinusoid span two dimensions: G is singular
  ar->configure(config);
  for (int k = 0; k < 400; ++k) {
    const double t = 0.1 * k;
    w->add(t, sinusoids(t));
    const WindowHistory history(w->axes);
    if (history.newest_bin_opened() && ar->add_rows(history)) ar->refit();
  }
  ASSERT_TRUE(ar->ready());
  const WindowHistory history(w->axes);
  KnotOffsets offsets;
  ar->knot_offsets(history, offsets);
  ASSERT_TRUE(offsets.axis_valid && offsets.cross_valid);
  const double s = history.stamp_s(0);
  for (int j = 2; j < kAutoregressionKnots; j += 2) {
    const Coordinates truth = sinusoids(s + j * kAutoregressionKnotStep_s) - sinusoids(s);
    for (int i = 0; i < kGpOutputs; ++i) EXPECT_NEAR(offsets.axis(i, j), truth(i), 1e-6) << i << j;
    for (int i = 0; i < kCrossAxes; ++i) EXPECT_NEAR(offsets.cross(i, j), truth(i), 1e-6) << i << j;
  }
}

TEST(PredictionStack, WeighsIndependentErrorsByTheirInverseVariance) {
  auto w = std::make_unique<Windows>(0.05);
  PredictionStack stack;
  StackConfig config;
  config.memory_s = 400.0;  // long memory: the weights settle near their expectation
  stack.configure(config);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  const double sd[kStackCandidates] = {1.0, 2.0, 2.0};
  for (int k = 0; k < 8000; ++k) {
    const double t = 0.1 * k;
    w->add(t, sinusoids(t));
    CandidatePredictions p;
    const Coordinates truth = sinusoids(t + config.horizon_s);
    for (int i = 0; i < kGpOutputs; ++i)
      for (int c = 0; c < kStackCandidates; ++c) p(i, c) = truth(i) + sd[c] * n(rng);
    stack.score(WindowHistory(w->axes));
    stack.record(t + config.horizon_s, p);
  }
  // Errors interpolated between samples differ from the truth by ~1e-3: negligible here.
  for (int i = 0; i < kCrossAxes; ++i) {  // w ~ (1, 1/4, 1/4) / 1.5
    EXPECT_NEAR(stack.weights()(i, 0), 2.0 / 3.0, 0.05) << i;
    EXPECT_NEAR(stack.weights()(i, 1), 1.0 / 6.0, 0.05) << i;
    EXPECT_NEAR(stack.weights()(i, 2), 1.0 / 6.0, 0.05) << i;
  }
  for (int i = kCrossAxes; i < kGpOutputs; ++i) {  // rotations: gp and ar only, (1, 1/4) / 1.25
    EXPECT_NEAR(stack.weights()(i, 0), 0.8, 0.05) << i;
    EXPECT_NEAR(stack.weights()(i, 1), 0.2, 0.05) << i;
    EXPECT_EQ(stack.weights()(i, 2), 0.0) << i;
  }
  EXPECT_GT(stack.scored(0), 7900u);
  EXPECT_EQ(stack.dropped_records(), 0u);
}

TEST(PredictionStack, RunsOnTheGpAloneUntilEnoughRecordsAreScored) {
  auto w = std::make_unique<Windows>(0.05);
  PredictionStack stack;
  stack.configure(StackConfig{});
  for (int k = 0; k < 10; ++k) {
    const double t = 0.1 * k;
    w->add(t, sinusoids(t));
    CandidatePredictions p = CandidatePredictions::Constant(5.0);  // gp wrong, others right
    stack.score(WindowHistory(w->axes));
    stack.record(t + 0.15, p);
  }
  EXPECT_LT(stack.scored(0), static_cast<std::uint32_t>(kMinScoredRecords));
  EXPECT_EQ(stack.weights().col(0), Coordinates::Ones());
}

MotionPredictorConfig stacked_config(bool deferred) {
  MotionPredictorConfig config;
  for (auto& h : config.axes) h = kHyper;
  config.deferred_work = deferred;
  config.autoregression.enabled = true;
  return config;
}

TEST(MotionPredictorStack, DeferredStepsGiveTheSamePredictionAsDoingItAllAtOnce) {
  auto now = std::make_unique<MotionPredictor>();
  auto deferred = std::make_unique<MotionPredictor>();
  ASSERT_TRUE(now->configure(stacked_config(false)).ok());
  ASSERT_TRUE(deferred->configure(stacked_config(true)).ok());
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.1);
  auto prediction_now = std::make_unique<HorizonPrediction>();
  auto prediction_deferred = std::make_unique<HorizonPrediction>();
  for (int k = 0; k < 60 * 90; ++k) {  // 90 s at 60 Hz with a drifting period
    const double t = k / 60.0;
    Coordinates c = sinusoids(t * (1.0 + 0.002 * t));
    for (int i = 0; i < kGpOutputs; ++i) c(i) += noise(rng);
    ASSERT_EQ(now->add_coordinates(t, c), SampleVerdict::kAccepted);
    ASSERT_EQ(deferred->add_coordinates(t, c), SampleVerdict::kAccepted);
    while (deferred->deferred_step()) {
    }
    EXPECT_FALSE(now->deferred_step());
  }
  ASSERT_TRUE(now->autoregression_ready());
  EXPECT_LT(now->stack_weights()(0, 0), 1.0) << "the stack is in use";
  EXPECT_NEAR((now->stack_weights() - deferred->stack_weights()).cwiseAbs().maxCoeff(), 0.0, 1e-9);
  const double t_first = now->newest_sample_time_s() + 0.02;
  now->predict_horizon(t_first, *prediction_now);
  deferred->predict_horizon(t_first, *prediction_deferred);
  EXPECT_LT((prediction_now->mean - prediction_deferred->mean).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((prediction_now->mean_rate - prediction_deferred->mean_rate).cwiseAbs().maxCoeff(),
            1e-8);
}

TEST(MotionPredictorStack, TheAutoregressionsRampInOverTheFirstLeads) {
  auto p = std::make_unique<MotionPredictor>();
  ASSERT_TRUE(p->configure(stacked_config(false)).ok());
  std::mt19937_64 rng(9);
  std::normal_distribution<double> noise(0.0, 0.1);
  for (int k = 0; k < 10 * 60; ++k) {  // 60 s at 10 Hz: one sample per bin
    const double t = 0.1 * k;
    Coordinates c = sinusoids(t * (1.0 + 0.003 * t));
    for (int i = 0; i < kGpOutputs; ++i) c(i) += noise(rng);
    ASSERT_EQ(p->add_coordinates(t, c), SampleVerdict::kAccepted);
  }
  ASSERT_LT(p->stack_weights()(1, 0), 1.0) << "the stack is in use";
  const double s_n = p->newest_sample_time_s();  // = the newest bin's stamp at 10 Hz
  auto h = std::make_unique<HorizonPrediction>();
  p->predict_horizon(s_n, *h, 0u);
  AxisPrediction gp;
  for (int i = 0; i < kGpOutputs; ++i) {
    p->axis(i).predict(p->phase_time(s_n), kSamplePeriod_s * p->phase_clock().rate(),
                       kHorizonPoints, 0u, gp);
    // s_n is a knot of the horizon (on the 50 ms grid): its kept kernel row, to rounding.
    EXPECT_NEAR(h->mean(i, 0), gp.mean(0), 1e-9) << "lead 0: the GP alone, axis " << i;
    // At and beyond ramp_s the autoregressions have their full weight: the blend moves away.
    const int full = static_cast<int>(std::ceil(p->config().stack.ramp_s / kSamplePeriod_s));
    EXPECT_GT(std::abs(h->mean(i, full) - gp.mean(full)), 1e-9) << i;
  }
}

// The control loop's schedule: one deferred_step() per 5 ms cycle, told whether the cycle
// inserted a sample. A bin's seven jobs (six drops, the refit) finish before the next bin opens
// at 60 and 120 Hz; at 60 Hz (three or four samples per bin: at least seven quiet cycles) none
// runs in a cycle that inserted a sample, at 120 Hz (six or seven per bin) some must.
struct ScheduleCount {
  int bins = 0;  // bins opened on a full window
  int late = 0;  // bins that opened before the last bin's drops were made
  int jobs_in_sample_cycles = 0;
};

ScheduleCount run_control_loop(double rate_hz) {
  auto p = std::make_unique<MotionPredictor>();
  ScheduleCount count;
  if (!p->configure(stacked_config(true)).ok()) return count;
  int next = 0;
  for (int cycle = 0; cycle < 60 * 200; ++cycle) {  // 60 s of 5 ms cycles
    const double now_s = cycle * kSamplePeriod_s;
    bool inserted = false;
    while (next / rate_hz <= now_s + 1e-12) {
      const double t = next / rate_hz;
      const bool full = p->ready();
      int over = 0;
      for (int i = 0; i < kGpOutputs; ++i) over += p->axis(i).size() > kGpWindow ? 1 : 0;
      if (p->add_coordinates(t, sinusoids(t)) != SampleVerdict::kAccepted) return count;
      const SlidingWindowGp& axis = p->axis(0);
      if (full && axis.count(axis.size() - 1) == 1) {
        ++count.bins;
        if (over > 0) ++count.late;
      }
      inserted = true;
      ++next;
    }
    if (p->deferred_step(inserted) && inserted) ++count.jobs_in_sample_cycles;
  }
  return count;
}

TEST(MotionPredictorStack, AControlLoopFinishesEveryBinsJobsBeforeTheNextBin) {
  const ScheduleCount at60 = run_control_loop(60.0);
  EXPECT_GT(at60.bins, 700);  // ~50 s on a full window, bins of 50 or 67 ms
  EXPECT_EQ(at60.late, 0);
  EXPECT_EQ(at60.jobs_in_sample_cycles, 0);
  const ScheduleCount at120 = run_control_loop(120.0);
  EXPECT_GT(at120.bins, 800);
  EXPECT_EQ(at120.late, 0);
  EXPECT_GT(at120.jobs_in_sample_cycles, 0) << "six samples per bin leave four quiet cycles";
}

TEST(MotionPredictorStack, InvalidSettingsAreRefused) {
  auto p = std::make_unique<MotionPredictor>();  // ~1 MB: never on the stack
  MotionPredictorConfig config = stacked_config(false);
  config.autoregression.axis_lags = kMaxAxisLags + 1;
  EXPECT_EQ(p->configure(config).error, PredictorConfigError::kAutoregression);
  config = stacked_config(false);
  config.stack.horizon_s = std::nan("");
  EXPECT_EQ(p->configure(config).error, PredictorConfigError::kAutoregression);
  config = stacked_config(false);
  config.autoregression.memory_s = 0.0;
  EXPECT_EQ(p->configure(config).error, PredictorConfigError::kAutoregression);
}

}  // namespace
}  // namespace needle::gp
