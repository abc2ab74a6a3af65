// The closed loop on real breathing (tests/data/real_traces, 10 Hz external markers): the
// simulator replays the trace as the target's motion (60 Hz tracker, 0.1 mm noise), the GP is
// fitted on its pre-operative recording as needle_insertion does. On this trace the GP's
// one-step innovations of normal breaths are about twice as wide as its predictive sd: judged
// against the model's sd alone the supervisor held on "prediction untrusted" ~26 times in 40 s,
// and while holding the needle did not follow the breathing. With the innovation calibration
// (firmware/gp/innovation_calibration.hpp) it does not hold, and the run without it shows that
// the check can fail.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "firmware/control/controller.hpp"
#include "sim_host/runner/closed_loop.hpp"

namespace needle::runner {
namespace {

struct Outcome {
  nlohmann::json summary;
  int untrusted_holds = 0;  // supervisor transitions with reason prediction_untrusted
};

Outcome run(double max_scale, const std::string& name) {
  SetupOptions o;
  o.scenario_file = std::string(NEEDLE_SOURCE_DIR) + "/sim_host/sim/scenarios/default.json";
  o.motion_trace_file =
      std::string(NEEDLE_TEST_DATA_DIR) + "/real_traces/201205101522-UCC-1-N-138-6.csv";
  RunSetup setup;
  make_setup(o, setup);
  setup.controller.innovation.max_scale = max_scale;
  LoopOptions loop;
  loop.bus = Bus::kDirect;
  loop.duration_s = 40.0;
  loop.out_dir = (std::filesystem::temp_directory_path() / ("needle_real_" + name)).string();
  loop.progress = false;
  Outcome out;
  out.summary = run_closed_loop(setup, loop);
  std::ifstream transitions(loop.out_dir + "/transitions.txt");
  std::stringstream text;
  text << transitions.rdbuf();
  for (std::size_t at = text.str().find("prediction_untrusted"); at != std::string::npos;
       at = text.str().find("prediction_untrusted", at + 1))
    ++out.untrusted_holds;
  const nlohmann::json& s = out.summary;
  std::printf(
      "%s: %d untrusted holds, tip vs truth rms %.3f max %.3f mm, sd scale x %.2f y %.2f "
      "z %.2f\n",
      name.c_str(), out.untrusted_holds, s["tip_error_vs_truth_mm"]["rms"].get<double>(),
      s["tip_error_vs_truth_mm"]["max"].get<double>(),
      s["predictor"]["innovation_sd_scale"]["x_mm"].get<double>(),
      s["predictor"]["innovation_sd_scale"]["y_mm"].get<double>(),
      s["predictor"]["innovation_sd_scale"]["z_mm"].get<double>());
  return out;
}

TEST(ClosedLoopRealTrace, NormalBreathingDoesNotHoldTheInsertion) {
  const Outcome calibrated = run(gp::InnovationCalibrationConfig{}.max_scale, "calibrated");
  const nlohmann::json& s = calibrated.summary;
  SCOPED_TRACE(s.dump(1));
  EXPECT_EQ(calibrated.untrusted_holds, 0);
  EXPECT_EQ(s["supervisor_final_reason"], "insertion_complete");
  EXPECT_GT(s["tip_error_vs_truth_mm"]["samples"].get<int>(), 2000) << "insertion never started";
  EXPECT_LE(s["tip_error_vs_truth_mm"]["max"].get<double>(), 0.5);
  EXPECT_LE(s["tip_error_vs_truth_mm"]["rms"].get<double>(), 0.15);
  for (const char* axis : {"x_mm", "y_mm", "z_mm"}) {
    const double scale = s["predictor"]["innovation_sd_scale"][axis].get<double>();
    EXPECT_GT(scale, 1.2) << axis << ": the model's sd is too narrow on this trace";
    EXPECT_LE(scale, 2.0) << axis << ": never more than max_scale 4 allows";
  }

  const Outcome model_sd = run(1.0, "model_sd");  // the calibration off: the model's sd alone
  EXPECT_GE(model_sd.untrusted_holds, 5);
  EXPECT_GT(model_sd.summary["tip_error_vs_truth_mm"]["max"].get<double>(),
            s["tip_error_vs_truth_mm"]["max"].get<double>());
}

}  // namespace
}  // namespace needle::runner
