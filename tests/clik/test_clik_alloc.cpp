// The reference generation allocates nothing: operator new / malloc counted and Eigen's
// run-time malloc check armed around 200 cycles of HorizonGenerator::generate.
#include <gtest/gtest.h>

#include "tests/clik/clik_scenario.hpp"
#include "tests/support/alloc_counter.hpp"

namespace needle::clik {
namespace {

TEST(ClikAlloc, GenerateAllocatesNothing) {
  static PathWindow window;
  static PredictedTargetMotion motion;
  static HorizonReference reference;
  HorizonDiagnostics diagnostics;
  HorizonGenerator generator(scenario::parameters());
  ASSERT_TRUE(generator.reset(scenario::entry_q_rad()));
  int ok = 0;
  {
    needle::test::AllocationGuard guard;
    for (int n = 0; n < 200; ++n) {
      scenario::fill_window(n * kSamplePeriod_s, window);
      scenario::fill_motion(n * kSamplePeriod_s, motion);
      ok += generator.generate(window, motion, reference, diagnostics) == ClikStatus::kOk;
    }
    EXPECT_EQ(guard.count(), 0u);
  }
  EXPECT_EQ(ok, 200);
}

}  // namespace
}  // namespace needle::clik
