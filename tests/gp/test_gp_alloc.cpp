// Zero heap allocations in the predictor's cycle: add_sample() with decimation, dropped and
// invalid samples, rank-1 drops, and predict_horizon() (malloc/new counter + Eigen's
// runtime no-malloc check, see tests/support/alloc_counter.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "firmware/gp/motion_predictor.hpp"
#include "tests/support/alloc_counter.hpp"

namespace needle::gp {
namespace {

TEST(GpAllocation, UpdateAndPredictDoNotAllocate) {
  auto predictor = std::make_unique<MotionPredictor>();
  auto horizon = std::make_unique<HorizonPrediction>();
  MotionPredictorConfig config;
  for (auto& h : config.axes) h = {30.0, 12.0, 1.3, 4.1, 0.02};
  config.goal.abc_deg = Eigen::Vector3d(30.0, 0.0, 180.0);
  ASSERT_TRUE(predictor->configure(config).ok());
  TrackerSample s;
  double sum = 0.0;
  std::size_t allocations = 0;
  {
    test::AllocationGuard guard;
    for (int cycle = 0; cycle < 3200;
         ++cycle) {  // 16 s of 5 ms cycles, tracker at 67 Hz (window full at ~12 s)
      const double t = cycle * kSamplePeriod_s;
      if (cycle % 3 == 0) {
        s.t_s = t + 0.0007 * std::sin(cycle);
        s.valid = cycle % 51 != 0;
        s.position_mm = Eigen::Vector3d(std::sin(t), 2.0 * std::cos(t),
                                        -10.0 * std::pow(std::cos(t * 0.78), 4));
        s.abc_deg = Eigen::Vector3d(30.0 + 0.2 * std::sin(t), 0.1, 179.9 + 0.3 * std::sin(t));
        predictor->add_sample(s);
      }
      predictor->predict_horizon(t + 0.015, *horizon);
      sum += horizon->mean(2, kHorizonPoints - 1);
    }
    allocations = guard.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_TRUE(std::isfinite(sum));
  EXPECT_TRUE(predictor->ready());
  EXPECT_GT(predictor->counters().rejected, 0u);
  if (!test::counts_malloc())
    GTEST_LOG_(INFO) << "malloc not counted in this build (sanitizer): operator new only";
}

}  // namespace
}  // namespace needle::gp
