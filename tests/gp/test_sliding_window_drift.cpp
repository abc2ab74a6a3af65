// Sliding-window factor after many updates (jitter, dropouts, gaps, samples merged into bins)
// against a fresh Cholesky factorisation of the same window's matrix, to 1e-9 relative.
// NEEDLE_GP_SLIDING_UPDATES sets the number of updates (default 10^6; the cross build under
// qemu sets a shorter run).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <memory>
#include <random>

#include "firmware/gp/sliding_window_gp.hpp"
#include "tests/gp/fresh_factorisation.hpp"

namespace needle::gp {
namespace {

long update_count() {
  const char* text = std::getenv("NEEDLE_GP_SLIDING_UPDATES");
  if (text == nullptr) return 1000000;
  const long n = std::strtol(text, nullptr, 10);
  return n > 0 ? n : 1000000;
}

TEST(SlidingWindowDrift, ManyUpdatesWithJitterAndDropoutsMatchAFreshFactorisation) {
  const long updates = update_count();
  const QuasiPeriodicHyperparameters h{30.0, 12.0, 1.3, 4.1, 0.02};
  auto gp = std::make_unique<SlidingWindowGp>();
  ASSERT_EQ(gp->configure(h, kGpWindow, 0.030), WindowConfigError::kNone);

  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> jitter(-0.002, 0.002);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.12);
  const double period_60hz = 1.0 / 60.0;
  long inserted = 0;
  long tick = 0;
  long checks = 0;
  double worst_factor = 0.0;
  double worst_alpha = 0.0;
  const long check_every = std::max(1L, updates / 5);
  while (inserted < updates) {
    ++tick;
    const double t = tick * period_60hz + jitter(rng);
    if (unit(rng) < 0.03) continue;  // dropout
    if (tick % 2000 < 20) continue;  // a 0.33 s gap every 33 s
    const double y = -10.0 * std::pow(std::cos(3.14159265358979 * t / 4.1), 4) + noise(rng);
    ASSERT_TRUE(gp->insert(t, y).inserted) << "at update " << inserted;
    ++inserted;
    if (inserted % check_every == 0 || inserted == updates) {
      const FactorError e = compare_with_fresh_factorisation(*gp);
      worst_factor = std::max(worst_factor, e.factor);
      worst_alpha = std::max(worst_alpha, e.alpha);
      ++checks;
    }
  }
  EXPECT_EQ(gp->size(), kGpWindow);
  EXPECT_GE(checks, 2);
  EXPECT_LE(worst_factor, 1e-9);
  EXPECT_LE(worst_alpha, 1e-9);
  RecordProperty("updates", static_cast<int>(updates));
  std::printf(
      "updates %ld, final t = %.1f s: max relative factor difference %.3e, mean difference %.3e\n",
      updates, gp->time_s(gp->size() - 1), worst_factor, worst_alpha);
}

}  // namespace
}  // namespace needle::gp
