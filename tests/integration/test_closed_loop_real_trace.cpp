// The closed loop on real breathing (tests/data/real_traces, 10 Hz external markers): the
// simulator replays the trace as the target's motion (60 Hz tracker, 0.1 mm noise), the GP is
// fitted on its pre-operative recording as needle_insertion does. On this trace the GP's
// one-step innovations of normal breaths are about twice as wide as its predictive sd: judged
// against the model's sd alone the supervisor held on "prediction untrusted" ~26 times in 40 s,
// and while holding the needle did not follow the breathing. With the innovation calibration
// (firmware/gp/innovation_calibration.hpp) it does not hold, and the run without it shows that
// the check can fail. The calibration widens the gates by up to 2 on this trace; a 5 mm marker
// swap (the size the parameter-file check guarantees to see) must still stop the insertion.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/control/controller.hpp"
#include "sim_host/runner/closed_loop.hpp"

namespace needle::runner {
namespace {

struct Outcome {
  nlohmann::json summary;
  int untrusted_holds = 0;             // supervisor transitions with reason prediction_untrusted
  std::vector<double> untrusted_at_s;  // their times
};

Outcome run(double max_scale, const std::string& name,
            const std::function<void(RunSetup&)>& modify = {}) {
  SetupOptions o;
  o.scenario_file = std::string(NEEDLE_SOURCE_DIR) + "/sim_host/sim/scenarios/default.json";
  o.motion_trace_file =
      std::string(NEEDLE_TEST_DATA_DIR) + "/real_traces/201205101522-UCC-1-N-138-6.csv";
  RunSetup setup;
  make_setup(o, setup);
  setup.controller.innovation.max_scale = max_scale;
  if (modify) modify(setup);
  LoopOptions loop;
  loop.bus = Bus::kDirect;
  loop.duration_s = 40.0;
  loop.out_dir = (std::filesystem::temp_directory_path() / ("needle_real_" + name)).string();
  loop.progress = false;
  Outcome out;
  out.summary = run_closed_loop(setup, loop);
  // Lines "cycle t_s from -> to (reason)".
  std::ifstream transitions(loop.out_dir + "/transitions.txt");
  std::string line;
  while (std::getline(transitions, line)) {
    if (line.find("(prediction_untrusted)") == std::string::npos) continue;
    std::istringstream fields(line);
    long cycle = 0;
    double t_s = 0.0;
    fields >> cycle >> t_s;
    ++out.untrusted_holds;
    out.untrusted_at_s.push_back(t_s);
  }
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

TEST(ClosedLoopRealTrace, AFiveMillimetreMarkerSwapIsStillCaughtWithTheWidenedGates) {
  constexpr double kSwap_s = 26.0;  // in the insertion (approach ends at ~21 s)
  const Outcome o = run(gp::InnovationCalibrationConfig{}.max_scale, "swap", [](RunSetup& s) {
    sim::TrackerFault f;
    f.kind = sim::TrackerFault::Kind::kOffset;
    f.start_s = kSwap_s;
    f.duration_s = 1.0;
    f.magnitude_mm = 5.0;
    f.direction = {0.0, 1.0, 0.0};
    s.scenario.tracker.faults.push_back(f);
  });
  const nlohmann::json& s = o.summary;
  SCOPED_TRACE(s.dump(1));
  ASSERT_EQ(o.untrusted_holds, 1) << "one hold, for the swap, none for the breathing";
  std::printf("swap at %.3f s, held at %.3f s\n", kSwap_s, o.untrusted_at_s[0]);
  // Three suspect samples at 60 Hz after the tracker's latency: well within 0.1 s.
  EXPECT_GE(o.untrusted_at_s[0], kSwap_s);
  EXPECT_LE(o.untrusted_at_s[0], kSwap_s + 0.1);
  for (const char* axis : {"x_mm", "y_mm", "z_mm"})
    EXPECT_GT(s["predictor"]["innovation_sd_scale"][axis].get<double>(), 1.2)
        << axis << ": the gates were widened when the swap came";
  EXPECT_EQ(s["supervisor_final_reason"], "insertion_complete") << "resumes after the swap";
}

}  // namespace
}  // namespace needle::runner
