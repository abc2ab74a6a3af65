// The breathing phase clock (firmware/gp/breathing_phase_clock.hpp): period estimate from
// mean crossings, phase time continuity and monotonicity, robustness to noise and gaps.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "firmware/gp/breathing_phase_clock.hpp"

namespace needle::gp {
namespace {

PhaseClockConfig config(double p_ref) {
  PhaseClockConfig c;
  c.reference_period_s = p_ref;
  c.min_hysteresis = 0.5;  // 5 x the 0.1 mm noise below
  return c;
}

// Lujan breathing (cos^4) of 10 mm with a phase phi(t): one breath per unit of phi / (2 pi).
double lujan_mm(double phase_rad) { return -10.0 * std::pow(std::cos(0.5 * phase_rad), 4); }

TEST(BreathingPhaseClock, RejectsBadConfigurations) {
  PhaseClockConfig c = config(4.0);
  EXPECT_EQ(validate(c), PhaseClockConfigError::kNone);
  EXPECT_EQ(validate(PhaseClockConfig{}), PhaseClockConfigError::kNone) << "disabled is valid";
  c.reference_period_s = std::nan("");
  EXPECT_EQ(validate(c), PhaseClockConfigError::kPeriod);
  c = config(0.1);
  EXPECT_EQ(validate(c), PhaseClockConfigError::kPeriod);
  c = config(4.0);
  c.reference_axis = 6;
  EXPECT_EQ(validate(c), PhaseClockConfigError::kAxis);
  c = config(4.0);
  c.hysteresis_fraction = -0.1;
  EXPECT_EQ(validate(c), PhaseClockConfigError::kHysteresis);
  c = config(4.0);
  c.mean_time_constant_s = std::numeric_limits<double>::infinity();
  EXPECT_EQ(validate(c), PhaseClockConfigError::kTimeConstant);
}

TEST(BreathingPhaseClock, DisabledIsTheIdentity) {
  BreathingPhaseClock clock;
  clock.configure(PhaseClockConfig{});
  EXPECT_FALSE(clock.enabled());
  for (double t = 0.0; t < 10.0; t += 0.0173) EXPECT_EQ(clock.observe(t, lujan_mm(t)), t);
  EXPECT_EQ(clock.phase_time(12.5), 12.5);
  EXPECT_EQ(clock.rate(), 1.0);
}

// A constant true period P != p_ref: after a few breaths the estimate is P and one breath lasts
// p_ref in phase time, with 60 Hz samples, 0.1 mm noise and 3 % dropouts.
TEST(BreathingPhaseClock, MeasuresTheTruePeriodAndWarpsItToTheReference) {
  for (const double true_period : {3.4, 4.0, 4.7}) {
    BreathingPhaseClock clock;
    clock.configure(config(4.0));
    std::mt19937_64 rng(3);
    std::normal_distribution<double> noise(0.0, 0.1);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    double s_prev = -1e300, s_at_20 = 0.0, s_at_20_plus_3p = 0.0;
    for (int k = 0; k < 60 * 60; ++k) {
      const double t = k / 60.0;
      if (u(rng) < 0.03) continue;
      const double s = clock.observe(t, lujan_mm(2.0 * M_PI * t / true_period) + noise(rng));
      ASSERT_GT(s, s_prev) << "phase time strictly increases";
      s_prev = s;
    }
    EXPECT_NEAR(clock.period_estimate_s(), true_period, 0.01 * true_period);
    EXPECT_NEAR(clock.rate(), 4.0 / true_period, 0.01 * 4.0 / true_period);
    EXPECT_EQ(clock.ignored_intervals(), 0u) << "noise made no false crossings";
    EXPECT_GT(clock.accepted_intervals(), 2u * static_cast<unsigned>(60.0 / true_period) - 6u);
    // Phase time over three true periods, extrapolated: three reference periods.
    s_at_20 = clock.phase_time(60.0);
    s_at_20_plus_3p = clock.phase_time(60.0 + 3.0 * true_period);
    EXPECT_NEAR(s_at_20_plus_3p - s_at_20, 12.0, 0.12);
  }
}

// A period that drifts 4.0 -> 4.6 s over a minute is followed within a breath.
TEST(BreathingPhaseClock, FollowsASlowlyChangingPeriod) {
  BreathingPhaseClock clock;
  clock.configure(config(4.0));
  double phase = 0.0;
  double worst_late_error = 0.0;
  for (int k = 0; k < 60 * 80; ++k) {
    const double t = k / 60.0;
    const double period = 4.0 + 0.6 * std::fmin(t / 60.0, 1.0);
    phase += 2.0 * M_PI / 60.0 / period;
    clock.observe(t, lujan_mm(phase));
    if (t > 15.0)
      worst_late_error = std::fmax(worst_late_error, std::abs(clock.period_estimate_s() - period));
  }
  // The estimate follows the breath lengths (refreshed every half breath, gain 0.5): it lags the
  // drift (0.01 s/s) by about 1.5 periods, ~0.07 s; a stuck estimate would be 0.6 s off.
  EXPECT_LT(worst_late_error, 0.08);
}

// Gaps: a 1.5-breath occlusion must not be measured as one breath, and phase time stays continuous.
TEST(BreathingPhaseClock, AGapIsNotMeasuredAsABreath) {
  BreathingPhaseClock clock;
  clock.configure(config(4.0));
  const double true_period = 4.2;
  double s_before_gap = 0.0, t_before_gap = 0.0;
  for (int k = 0; k < 60 * 90; ++k) {
    const double t = k / 60.0;
    if (t > 40.0 && t < 46.3) continue;  // occlusion
    const double s = clock.observe(t, lujan_mm(2.0 * M_PI * t / true_period));
    if (t <= 40.0) {
      s_before_gap = s;
      t_before_gap = t;
    } else if (t_before_gap > 0.0) {
      // First sample after the gap: phase time advanced at the pre-gap rate.
      EXPECT_NEAR(s - s_before_gap, (t - t_before_gap) * 4.0 / true_period, 0.05);
      t_before_gap = -1.0;
    }
  }
  EXPECT_NEAR(clock.period_estimate_s(), true_period, 0.02);
  EXPECT_EQ(clock.ignored_intervals(), 0u) << "the gap reset the crossing bookkeeping";
}

// A flat signal (patient holding breath, or an axis without motion) never fires a crossing.
TEST(BreathingPhaseClock, NoMotionKeepsTheReferencePeriod) {
  BreathingPhaseClock clock;
  clock.configure(config(4.0));
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.1);
  for (int k = 0; k < 60 * 60; ++k) clock.observe(k / 60.0, 2.0 + noise(rng));
  EXPECT_EQ(clock.accepted_intervals() + clock.ignored_intervals(), 0u);
  EXPECT_EQ(clock.rate(), 1.0);
}

}  // namespace
}  // namespace needle::gp
