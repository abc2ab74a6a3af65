// The planner's time laws against their defining properties (finite differences, end values).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "codegen/path/speed_profile.hpp"

namespace needle::path {
namespace {

TEST(SpeedProfile, SmoothstepIsRestToRest) {
  EXPECT_EQ(quintic_smoothstep(0.0).value, 0.0);
  EXPECT_EQ(quintic_smoothstep(1.0).value, 1.0);
  for (double x : {0.0, 1.0}) {
    EXPECT_EQ(quintic_smoothstep(x).first, 0.0);
    EXPECT_EQ(quintic_smoothstep(x).second, 0.0);
  }
  const double h = 1e-6;
  for (double x : {0.1, 0.33, 0.5, 0.9}) {
    EXPECT_NEAR(quintic_smoothstep(x).first,
                (quintic_smoothstep(x + h).value - quintic_smoothstep(x - h).value) / (2 * h),
                1e-8);
    EXPECT_NEAR(quintic_smoothstep(x).second,
                (quintic_smoothstep(x + h).first - quintic_smoothstep(x - h).first) / (2 * h),
                1e-7);
  }
}

TEST(SpeedProfile, FeedCoversTheDepthWithC2Velocity) {
  const FeedProfile feed(0.10, 0.005, 1.0);
  EXPECT_DOUBLE_EQ(feed.duration_s(), 0.10 / 0.005 + 1.0);
  EXPECT_EQ(feed.position_m(0.0), 0.0);
  EXPECT_NEAR(feed.position_m(feed.duration_s()), 0.10, 1e-15);
  EXPECT_EQ(feed.speed_m_s(0.0), 0.0);
  EXPECT_EQ(feed.speed_m_s(feed.duration_s()), 0.0);
  EXPECT_DOUBLE_EQ(feed.speed_m_s(10.0), 0.005);
  const double h = 1e-6;
  double max_speed = 0.0;
  for (double t = 0.01; t < feed.duration_s(); t += 0.0137) {
    EXPECT_NEAR(feed.speed_m_s(t), (feed.position_m(t + h) - feed.position_m(t - h)) / (2 * h),
                1e-9)
        << t;
    EXPECT_NEAR(feed.acceleration_m_s2(t),
                (feed.speed_m_s(t + h) - feed.speed_m_s(t - h)) / (2 * h), 1e-7)
        << t;
    max_speed = std::max(max_speed, feed.speed_m_s(t));
  }
  EXPECT_LE(max_speed, 0.005 + 1e-15);
  // Acceleration continuous across the ramp ends (C2 velocity... position C3).
  for (double t : {1.0, feed.duration_s() - 1.0}) {
    EXPECT_NEAR(feed.acceleration_m_s2(t - 1e-9), feed.acceleration_m_s2(t + 1e-9), 1e-10);
    EXPECT_NEAR(feed.acceleration_m_s2(t), 0.0, 1e-12);
  }
}

TEST(SpeedProfile, ShortFeedShrinksTheRamps) {
  const FeedProfile feed(0.002, 0.005, 1.0);  // 2 mm at 5 mm/s: no room for 1 s ramps
  EXPECT_NEAR(feed.position_m(feed.duration_s()), 0.002, 1e-15);
  double max_speed = 0.0;
  for (double t = 0.0; t <= feed.duration_s(); t += 0.001)
    max_speed = std::max(max_speed, feed.speed_m_s(t));
  EXPECT_LE(max_speed, 0.005 + 1e-15);
}

}  // namespace
}  // namespace needle::path
