// score_run: scores a two-process run (needle_controller against lbr_sim) from their logs, with
// the in-process runner's recorder, so the figures mean the same as needle_insertion's:
//   score_run --controller-log C --sim-log S --path path.json --out OUT [--baseline OUT/reactive]
// C: needle_controller's cycles.csv and summary.json; S: lbr_sim's joints.csv (node time of each
// SYNC), target_truth.csv and truth_meta.json. Cycle k of the controller answered SYNC k + 1,
// whose node time is row k of joints.csv. Writes OUT/run.csv and OUT/summary.json (with the
// reactive baseline's figures and ratio when --baseline names its scored folder).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>

#include "codegen/path/path_file.hpp"
#include "hal/app/telemetry_log.hpp"
#include "sim_host/runner/run_recorder.hpp"
#include "sim_host/runner/truth_log.hpp"

namespace {

using namespace needle;

nlohmann::json read_json(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot open");
  return nlohmann::json::parse(f);
}

nlohmann::json score(const std::string& controller_dir, const std::string& sim_dir,
                     const path::PlannedPath& path, const std::string& out) {
  std::vector<app::LoggedCycle> cycles;
  std::string error;
  if (!app::read_telemetry_log(controller_dir + "/cycles.csv", cycles, error))
    throw std::runtime_error(error);
  const std::vector<double> sync_t = runner::read_sync_times(sim_dir + "/joints.csv");
  if (sync_t.size() < cycles.size())
    throw std::runtime_error("the simulator saw " + std::to_string(sync_t.size()) +
                             " SYNCs, the controller logged " + std::to_string(cycles.size()) +
                             " cycles: not the same run?");
  const runner::TruthLog truth(sim_dir);
  const nlohmann::json controller = read_json(controller_dir + "/summary.json");
  runner::RunRecorder recorder(out, path.samples, path.goal_position_m, truth);
  for (std::size_t k = 0; k < cycles.size(); ++k) {
    const app::LoggedCycle& c = cycles[k];
    recorder.record(c.telemetry, sync_t[k],
                    runner::CycleTiming{c.compute_us, c.lateness_us, c.deadline_miss});
  }
  nlohmann::json extra = {{"bus", controller.value("interface", "?")},
                          {"lockstep", controller.value("lockstep", false)},
                          {"processes", 2},
                          {"insertion_speed_m_s", path.report.feed_speed_m_s},
                          {"duration_s", static_cast<double>(cycles.size()) * kSamplePeriod_s}};
  for (const char* key :
       {"frames_lost", "missing_feedback", "tracker_samples_received", "rx_dropped", "exit",
        "transitions", "drives_disabled_at_stop", "bus_log_lines"})
    if (controller.contains(key)) extra[key] = controller[key];
  nlohmann::json s = recorder.summary(extra);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "score_run: summary.json and run.csv of a needle_controller + lbr_sim run, from their logs"};
  std::string controller_dir, sim_dir, path_file, out, baseline;
  app.add_option("--controller-log", controller_dir, "needle_controller --log-dir")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("--sim-log", sim_dir, "lbr_sim --log-dir")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("--path", path_file, "the path file the controller ran")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--out", out, "output folder (run.csv, summary.json)")->required();
  app.add_option("--baseline", baseline,
                 "scored folder of the reactive baseline run (adds the ratio)");
  CLI11_PARSE(app, argc, argv);
  try {
    path::PlannedPath path;
    path::PlannerMargins margins;
    std::string error;
    if (!path::read_path_file(path_file, path, margins, error))
      throw std::runtime_error(path_file + ": " + error);
    std::filesystem::create_directories(out);
    nlohmann::json s = score(controller_dir, sim_dir, path, out);
    if (!baseline.empty()) {
      const nlohmann::json b = read_json(baseline + "/summary.json");
      const double p = s["tip_error_vs_truth_mm"]["rms"].get<double>();
      const double r = b["tip_error_vs_truth_mm"]["rms"].get<double>();
      s["reactive_baseline"] = {{"tip_error_vs_truth_mm", b["tip_error_vs_truth_mm"]},
                                {"tip_error_vs_truth_deg", b["tip_error_vs_truth_deg"]},
                                {"tip_error_vs_reference_mm", b["tip_error_vs_reference_mm"]},
                                {"rms_ratio_reactive_over_predictive", p > 0 ? r / p : 0.0}};
    }
    std::ofstream(out + "/summary.json") << s.dump(2) << '\n';
    std::printf(
        "score_run %s: tip vs reference max %.4f mm / %.5f deg | tip vs truth rms %.4f mm, max "
        "%.4f mm, max %.4f deg"
        " | GP 150 ms rms %.4f mm | final %s (%s)\n",
        out.c_str(), s["tip_error_vs_reference_mm"]["max"].get<double>(),
        s["tip_error_vs_reference_deg"]["max"].get<double>(),
        s["tip_error_vs_truth_mm"]["rms"].get<double>(),
        s["tip_error_vs_truth_mm"]["max"].get<double>(),
        s["tip_error_vs_truth_deg"]["max"].get<double>(),
        s["gp_prediction_error_150ms_mm"]["rms"].get<double>(),
        s["supervisor_final_state"].get<std::string>().c_str(),
        s["supervisor_final_reason"].get<std::string>().c_str());
    if (s.contains("reactive_baseline"))
      std::printf("reactive / predictive tip-vs-truth rms: %.2f\n",
                  s["reactive_baseline"]["rms_ratio_reactive_over_predictive"].get<double>());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "score_run: %s\n", e.what());
    return 1;
  }
  return 0;
}
