// The MPC constants generator (codegen/mpc): the header in this build carries the hash of the
// current inputs file (so a stale header, one the build failed to regenerate, fails here); the
// hash changes with the inputs; and bad inputs are rejected with a clear message and a non-zero
// exit status of the generator executable.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "codegen/mpc/mpc_constants.hpp"
#include "firmware/common/dimensions.hpp"
#include "firmware/mpc/generated/mpc_constants.hpp"
#include "firmware/robot/joint_limits.hpp"

namespace needle::codegen::mpc {
namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

const std::string kInputsPath = NEEDLE_MPC_INPUTS_PATH;
const std::string kGenerator = NEEDLE_MPC_GENERATOR_PATH;

struct RunResult {
  int status = -1;
  std::string output;  // stderr and stdout
};

RunResult run_generator(const std::string& input_text, const std::string& tag) {
  const std::string dir = ::testing::TempDir();
  const std::string in_path = dir + "mpc_codegen_" + tag + ".json";
  const std::string out_path = dir + "mpc_codegen_" + tag + ".hpp";
  std::ofstream(in_path, std::ios::binary) << input_text;
  std::remove(out_path.c_str());
  RunResult r;
  FILE* pipe =
      popen(("'" + kGenerator + "' '" + in_path + "' '" + out_path + "' 2>&1").c_str(), "r");
  if (pipe == nullptr) return r;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) r.output += buffer;
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  if (r.status == 0) r.output = read_file(out_path);
  return r;
}

nlohmann::json good_inputs() { return nlohmann::json::parse(read_file(kInputsPath)); }

TEST(MpcCodegen, GeneratedHeaderCarriesTheHashOfTheCurrentInputs) {
  const std::string text = read_file(kInputsPath);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(fnv1a64(text + kGeneratorVersion), needle::mpc::generated::kInputsHash)
      << "firmware/mpc/generated/mpc_constants.hpp is stale: the build did not regenerate it";
}

TEST(MpcCodegen, GeneratorOutputIsMarkedAndChangesWithTheInputs) {
  const RunResult same = run_generator(read_file(kInputsPath), "same");
  ASSERT_EQ(same.status, 0) << same.output;
  EXPECT_NE(same.output.find("GENERATED - DO NOT EDIT"), std::string::npos);
  char hash[24];
  std::snprintf(hash, sizeof hash, "%016llx",
                static_cast<unsigned long long>(needle::mpc::generated::kInputsHash));
  EXPECT_NE(same.output.find(hash), std::string::npos);
  nlohmann::json changed = good_inputs();
  changed["R"] = 3.0e-3;
  const RunResult other = run_generator(changed.dump(2), "changed");
  ASSERT_EQ(other.status, 0) << other.output;
  EXPECT_EQ(other.output.find(hash), std::string::npos);
  EXPECT_NE(other.output.find("kInputWeight = 0.0030000000000000001"), std::string::npos);
}

// The header the firmware is built with holds the firmware's Ts and N, and the robot's limits
// less the file's margins (never wider).
TEST(MpcCodegen, GeneratedHeaderAgreesWithTheFirmwareConstants) {
  namespace gen = needle::mpc::generated;
  EXPECT_EQ(gen::kSamplePeriod_s, needle::kSamplePeriod_s);
  EXPECT_EQ(gen::kHorizon, needle::kHorizonSteps);
  const nlohmann::json j = good_inputs();
  for (std::size_t k = 0; k < kJoints; ++k) {
    EXPECT_NEAR(gen::kPositionLimit_rad[k],
                robot::lbr_med7::kPositionLimit_rad[k] - j["margin_q_rad"].get<double>(), 1e-14)
        << k;
    EXPECT_NEAR(gen::kVelocityLimit_rad_per_s[k],
                robot::lbr_med7::kVelocityLimit_rad_s[k] - j["margin_qd_rad_per_s"].get<double>(),
                1e-14)
        << k;
    EXPECT_NEAR(
        gen::kAccelerationLimit_rad_per_s2[k],
        robot::lbr_med7::kAccelerationLimit_rad_s2[k] - j["margin_qdd_rad_per_s2"].get<double>(),
        1e-14)
        << k;
  }
}

// Each bad input: the generator exits non-zero and names the problem; parse_inputs agrees.
struct BadCase {
  const char* name;
  std::string text;
  const char* message;  // expected in the error text
};

std::vector<BadCase> bad_cases() {
  std::vector<BadCase> cases;
  auto with = [](const char* key, const nlohmann::json& value) {
    nlohmann::json j = good_inputs();
    j[key] = value;
    return j.dump(2);
  };
  auto without = [](const char* key) {
    nlohmann::json j = good_inputs();
    j.erase(key);
    return j.dump(2);
  };
  std::string truncated = good_inputs().dump(2);
  truncated.resize(truncated.size() / 2);
  cases.push_back({"malformed", truncated, "not a JSON object"});
  cases.push_back({"nan_literal",
                   with("R", 1.0).replace(with("R", 1.0).find("\"R\": 1.0"), 8, "\"R\": NaN"),
                   "not a JSON object"});
  cases.push_back({"missing_R", without("R"), "'R'"});
  cases.push_back({"missing_Qf", without("Qf"), "'Qf'"});
  cases.push_back({"string_weight", with("R", "nan"), "'R'"});
  cases.push_back({"negative_Q", with("Q", nlohmann::json::array({-1.0e6, 2.0e-3})), "weights"});
  cases.push_back({"zero_R", with("R", 0.0), "R > 0"});
  cases.push_back({"N_too_small", with("N", 1), "N must be"});
  cases.push_back({"N_too_large", with("N", 1000), "N must be"});
  cases.push_back({"N_fraction", with("N", 30.5), "N must be"});
  cases.push_back({"Ts_zero", with("Ts_s", 0.0), "Ts_s"});
  cases.push_back({"Ts_too_large", with("Ts_s", 5.0), "Ts_s"});
  cases.push_back({"limit_zero",
                   with("q_max_deg", nlohmann::json::array({170, 0, 170, 120, 170, 120, 175})),
                   "positive finite"});
  cases.push_back({"limit_negative",
                   with("qdd_max_rad_per_s2",
                        nlohmann::json::array({8.65, -5.44, 5.69, 11.01, 11.78, 13.76, 13.17})),
                   "positive finite"});
  cases.push_back(
      {"limit_count", with("qd_max_deg_per_s", nlohmann::json::array({98, 98})), "array of 7"});
  cases.push_back({"margin_eats_limit", with("margin_qdd_rad_per_s2", 20.0), "non-positive limit"});
  cases.push_back({"zero_fgm_eps", with("fgm_suboptimality", 0.0), "tolerances must be positive"});
  cases.push_back({"huge_cap", with("max_newton_iterations", 1e30), "max_newton_iterations"});
  // Ts, N and the limits have one definition, in the firmware: a file that differs is refused.
  cases.push_back({"Ts_differs_from_firmware", with("Ts_s", 0.004),
                   "Ts_s = 0.004 s differs from the controller's Ts, kSamplePeriod_s = 0.005 s"});
  cases.push_back(
      {"Ts_slightly_off", with("Ts_s", 0.005 * (1 + 1e-9)), "firmware/common/dimensions.hpp"});
  cases.push_back({"N_differs_from_firmware", with("N", 20), "kHorizonSteps = 30"});
  cases.push_back({"q_limit_differs_from_firmware",
                   with("q_max_deg", nlohmann::json::array({170, 120, 170, 120, 170, 125, 175})),
                   "q_max_deg[5] = 125 differs"});
  cases.push_back(
      {"qd_limit_differs_from_firmware",
       with("qd_max_deg_per_s", nlohmann::json::array({98, 98, 100, 130, 140, 180, 190})),
       "kVelocityLimit_rad_s"});
  cases.push_back({"qdd_limit_differs_from_firmware",
                   with("qdd_max_rad_per_s2",
                        nlohmann::json::array({8.65, 5.44, 5.69, 11.01, 11.78, 13.76, 13.0})),
                   "kAccelerationLimit_rad_s2"});
  return cases;
}

TEST(MpcCodegen, BadInputsGiveAClearErrorAndNonZeroExit) {
  for (const BadCase& c : bad_cases()) {
    ProblemInputs inputs;
    std::string error;
    EXPECT_FALSE(parse_inputs(c.text, inputs, error)) << c.name;
    EXPECT_NE(error.find(c.message), std::string::npos) << c.name << ": " << error;
    const RunResult r = run_generator(c.text, c.name);
    EXPECT_NE(r.status, 0) << c.name;
    EXPECT_NE(r.output.find("needle_mpc_codegen:"), std::string::npos)
        << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.name << ": " << r.output;
  }
}

TEST(MpcCodegen, UnreadableInputFileIsAnError) {
  FILE* pipe = popen(("'" + kGenerator + "' /nonexistent/mpc.json /dev/null 2>&1").c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  char buffer[512];
  std::string output;
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) output += buffer;
  const int raw = pclose(pipe);
  EXPECT_TRUE(WIFEXITED(raw) && WEXITSTATUS(raw) != 0);
  EXPECT_NE(output.find("cannot read"), std::string::npos) << output;
}

}  // namespace
}  // namespace needle::codegen::mpc
