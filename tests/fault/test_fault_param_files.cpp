// Parameter files at start-up: a missing, truncated, tampered, future-version or
// out-of-range GP parameter file, or an out-of-range intervention (path) file, stops the
// needle_insertion runner before anything is put on a bus: exit code non-zero, a message naming
// the file and the problem, no run started (no run.csv / summary.json: no drive was ever
// enabled). The envelope and readers are unit-tested in tests/codegen and fuzzed in tests/fuzz;
// this is the runner's behaviour. (The MPC tables are generated at build time and compiled in:
// no run-time file to tamper with.) Also the runner's other exit codes: 3 when a run never left
// start-up, 4 when a run ended in a fault stop (its logs still written).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "codegen/param_file/param_file.hpp"

namespace needle::fault {
namespace {

namespace fs = std::filesystem;

struct RunResult {
  int exit_code = -1;
  std::string output;  // stdout + stderr
  bool run_started = false;
};

fs::path work_dir() {
  const fs::path d = fs::temp_directory_path() / "needle_fault_param_files";
  fs::create_directories(d);
  return d;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

RunResult run_insertion(const std::string& extra_args) {
  const fs::path out = work_dir() / "out";
  fs::remove_all(out);
  const std::string cmd = std::string(NEEDLE_INSERTION_EXE) +
                          " --lockstep --duration-s 1 --no-baseline --no-plots --quiet --out " +
                          out.string() + " " + extra_args + " 2>&1";
  RunResult r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return r;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) r.output += buffer;
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.run_started = fs::exists(out / "run.csv") || fs::exists(out / "summary.json");
  return r;
}

std::string good_gp_file() {
  return read_text(std::string(NEEDLE_TEST_DATA_DIR) + "/closed_loop_gp_parameters.json");
}

void expect_refused(const RunResult& r, const std::string& file, const std::string& problem) {
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(file), std::string::npos)
      << "message does not name the file: " << r.output;
  EXPECT_NE(r.output.find(problem), std::string::npos)
      << "message does not say '" << problem << "': " << r.output;
  EXPECT_FALSE(r.run_started) << "the loop ran (drives may have been enabled): " << r.output;
}

TEST(FaultParamFiles, GoodFileStartsTheRun) {
  // The control case: the same command with the intact file runs (so the refusals below are
  // caused by the file, not by the command line).
  const fs::path f = work_dir() / "gp_good.json";
  write_text(f, good_gp_file());
  const RunResult r = run_insertion("--gp-params " + f.string());
  // 1 s is shorter than the GP window takes to fill: the run starts and never leaves start-up,
  // which the runner reports as an error of its own (exit 3, no "0.0000 mm" result).
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("never left start-up"), std::string::npos) << r.output;
  EXPECT_TRUE(r.run_started);
}

TEST(FaultParamFiles, RunEndingInAFaultStopExitsFour) {
  // A drive fault (EMCY + Fault state) at 0.5 s, during start-up: the supervisor goes to
  // fault_stop, the runner says so and exits 4, and the run's files are still written.
  nlohmann::json scenario = nlohmann::json::parse(
      read_text(std::string(NEEDLE_SOURCE_DIR) + "/sim_host/sim/scenarios/default.json"));
  scenario["faults"] =
      nlohmann::json::array({{{"kind", "drive_fault"}, {"at_s", 0.5}, {"node", 3}}});
  const fs::path s = work_dir() / "scenario_drive_fault.json";
  write_text(s, scenario.dump());
  const fs::path f = work_dir() / "gp_good.json";
  write_text(f, good_gp_file());
  const RunResult r = run_insertion("--gp-params " + f.string() + " --scenario " + s.string());
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("ended in a fault stop (drive_"), std::string::npos) << r.output;
  EXPECT_TRUE(r.run_started) << r.output;
}

TEST(FaultParamFiles, MissingGpFileIsRefused) {
  const fs::path f = work_dir() / "gp_missing.json";
  fs::remove(f);
  expect_refused(run_insertion("--gp-params " + f.string()), f.string(), "not exist");
}

TEST(FaultParamFiles, TruncatedGpFileIsRefused) {
  const std::string good = good_gp_file();
  const fs::path f = work_dir() / "gp_truncated.json";
  write_text(f, good.substr(0, good.size() / 2));
  expect_refused(run_insertion("--gp-params " + f.string()), f.string(), "not valid JSON");
}

TEST(FaultParamFiles, TamperedGpFileIsRefused) {
  std::string text = good_gp_file();
  const std::size_t at = text.find("\"signal_variance\": ");
  ASSERT_NE(at, std::string::npos);
  const std::size_t digit = text.find_first_of("123456789", at + 19);
  text[digit] = text[digit] == '9' ? '8' : static_cast<char>(text[digit] + 1);  // one digit changed
  const fs::path f = work_dir() / "gp_tampered.json";
  write_text(f, text);
  expect_refused(run_insertion("--gp-params " + f.string()), f.string(), "checksum mismatch");
}

TEST(FaultParamFiles, FutureVersionIsRefused) {
  nlohmann::json doc = nlohmann::json::parse(good_gp_file());
  const nlohmann::json rewritten =
      codegen::make_param_document(doc["format"].get<std::string>(), 2, doc["payload"]);
  const fs::path f = work_dir() / "gp_version2.json";
  write_text(f, rewritten.dump(2));
  expect_refused(run_insertion("--gp-params " + f.string()), f.string(), "version 2 not supported");
}

TEST(FaultParamFiles, OutOfRangeGpValueWithAValidChecksumIsRefused) {
  // Checksum recomputed over the bad payload: only the range check can catch it.
  nlohmann::json doc = nlohmann::json::parse(good_gp_file());
  doc["payload"]["axes"][2]["noise_variance"] = -0.01;
  const nlohmann::json rewritten =
      codegen::make_param_document(doc["format"].get<std::string>(), 1, doc["payload"]);
  const fs::path f = work_dir() / "gp_out_of_range.json";
  write_text(f, rewritten.dump(2));
  const RunResult r = run_insertion("--gp-params " + f.string());
  expect_refused(r, f.string(), "axes[2]");
}

// Plausible fields, implausible together (checksum valid): each would blind the supervision
// (a noise variance of 1e8 against a signal of 0.01 let a 15 mm cough and a 5 mm marker swap
// pass without a hold) or starve the GP (2 samples, spacing 0).
TEST(FaultParamFiles, ImplausibleGpCombinationsAreRefused) {
  struct Case {
    const char* name;
    void (*edit)(nlohmann::json&);
    const char* problem;
  };
  const Case cases[] = {
      {"noise_over_signal",
       [](nlohmann::json& p) {
         p["axes"][0]["noise_variance"] = 1e8;
         p["axes"][0]["signal_variance"] = 0.01;
       },
       "above signal_variance"},
      {"noise_too_large", [](nlohmann::json& p) { p["axes"][1]["noise_variance"] = 0.9; },
       "marker swap"},
      {"window_2_spacing_0",
       [](nlohmann::json& p) {
         p["window_samples"] = 2;
         p["min_spacing_s"] = 0.0;
       },
       "window_samples"},
      {"spacing_0", [](nlohmann::json& p) { p["min_spacing_s"] = 0.0; }, "min_spacing_s"},
      {"period_too_long", [](nlohmann::json& p) { p["axes"][2]["period_s"] = 500.0; },
       "breathing range"},
      {"window_shorter_than_period",
       [](nlohmann::json& p) {
         p["window_samples"] = 40;
         p["min_spacing_s"] = 0.01;
       },
       "shorter than one period"},
  };
  for (const Case& c : cases) {
    nlohmann::json doc = nlohmann::json::parse(good_gp_file());
    c.edit(doc["payload"]);
    const nlohmann::json rewritten =
        codegen::make_param_document(doc["format"].get<std::string>(), 1, doc["payload"]);
    const fs::path f = work_dir() / (std::string("gp_") + c.name + ".json");
    write_text(f, rewritten.dump(2));
    SCOPED_TRACE(c.name);
    expect_refused(run_insertion("--gp-params " + f.string()), f.string(), c.problem);
  }
}

TEST(FaultParamFiles, VersionBeyondThirtyTwoBitsIsRefused) {
  std::string text = good_gp_file();
  const std::size_t at = text.find("\"version\": 1");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 12, "\"version\": 4294967297");
  const fs::path f = work_dir() / "gp_version_2p32.json";
  write_text(f, text);
  expect_refused(run_insertion("--gp-params " + f.string()), f.string(),
                 "version 4294967297 not supported");
}

TEST(FaultParamFiles, DeeplyNestedFileIsRefusedWithoutACrash) {
  // 200 kB nested 100 000 deep (before: SIGSEGV in the recursive dump()).
  nlohmann::json doc = nlohmann::json::parse(good_gp_file());
  std::string text = doc.dump();
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  text.replace(text.find("\"source\":"), 9, "\"deep\":" + deep + ",\"source\":");
  const fs::path f = work_dir() / "gp_deep.json";
  write_text(f, text);
  const RunResult r = run_insertion("--gp-params " + f.string());
  expect_refused(r, f.string(), "nested deeper than");
  EXPECT_NE(r.exit_code, -1) << "killed by a signal";
}

TEST(FaultParamFiles, OutOfRangeInterventionFileIsRefused) {
  nlohmann::json doc = nlohmann::json::parse(
      read_text(std::string(NEEDLE_SOURCE_DIR) + "/codegen/path/default_intervention.json"));
  // The first number found in the intervention block, made absurd (a typo of the planner's input).
  nlohmann::json* block = doc.contains("intervention") ? &doc["intervention"] : &doc;
  std::string key;
  for (auto it = block->begin(); it != block->end(); ++it) {
    if (it.value().is_number_float()) {
      key = it.key();
      break;
    }
  }
  ASSERT_FALSE(key.empty());
  (*block)[key] = -1e9;
  const fs::path f = work_dir() / "intervention_out_of_range.json";
  write_text(f, doc.dump(2));
  const RunResult r = run_insertion("--gp-params " + (work_dir() / "gp_good.json").string() +
                                    " --intervention " + f.string());
  expect_refused(r, f.string(), key);
}

}  // namespace
}  // namespace needle::fault
