// Instruction-budget driver: 40 cycles of HorizonGenerator::generate (one full 31-point horizon
// each), every one a measured region for tests/timing/run_callgrind_budget.sh.
#include "tests/clik/clik_scenario.hpp"
#include "tests/timing/instruction_budget.hpp"

int main() {
  using namespace needle::clik;
  static PathWindow window;
  static PredictedTargetMotion motion;
  static HorizonReference reference;
  HorizonDiagnostics diagnostics;
  HorizonGenerator generator(scenario::parameters());
  if (!generator.reset(scenario::entry_q_rad())) return 1;
  int failures = 0;
  for (int n = 0; n < 40; ++n) {
    scenario::fill_window(n * needle::kSamplePeriod_s, window);
    scenario::fill_motion(n * needle::kSamplePeriod_s, motion);
    needle::timing::begin_region();
    const ClikStatus status = generator.generate(window, motion, reference, diagnostics);
    needle::timing::end_region();
    failures += status != ClikStatus::kOk;
  }
  return failures == 0 ? 0 : 1;
}
