// Bugs the fuzzers found, each as the smallest input that showed it (the raw inputs are replayed
// from tests/fuzz/regressions/ by test_fuzz_replay.cpp).
#include <gtest/gtest.h>

#include <string>

#include "codegen/param_file/param_file.hpp"
#include "firmware/can/bus_layout.hpp"
#include "firmware/can/codec.hpp"
#include "sim_host/sim/scenario.hpp"

namespace needle {
namespace {

// can_frames: an SDO download response (0x60) with non-zero bytes 4..7 was accepted, so the
// decoder dropped bytes it had not checked (reserved by CiA 301) and re-encoding changed the frame.
TEST(FuzzRegression, SdoDownloadAckWithReservedBytesIsRefused) {
  using namespace can;
  CanFrame frame;
  ASSERT_EQ(encode(SdoResponse{3, SdoResponse::Kind::kDownloadAck, 0x1017, 0, 0, 0}, frame),
            CodecStatus::kOk);
  SdoResponse clean;
  EXPECT_EQ(decode(frame, clean), CodecStatus::kOk);
  EXPECT_EQ(clean.kind, SdoResponse::Kind::kDownloadAck);
  EXPECT_EQ(clean.index, 0x1017);

  frame.data[7] = 0x51;  // the fuzzer's byte
  SdoResponse out{5, SdoResponse::Kind::kAbort, 0x1234, 9, 2, 77};
  EXPECT_EQ(decode(frame, out), CodecStatus::kReservedBitsSet);
  EXPECT_EQ(out.node, 5);  // untouched on rejection
  EXPECT_EQ(out.value, 77u);
}

// scenario: a number beyond double range made nlohmann::json throw out_of_range (406), which
// parse_scenario let through instead of a ScenarioError naming the file.
TEST(FuzzRegression, ScenarioNumberOverflowIsAScenarioError) {
  const std::string text =
      R"({"format": "needle-sim-scenario", "version": 1, "goal": {"abc_deg": [91e3080, 0, 0]}})";
  try {
    (void)sim::parse_scenario(text, "overflow.json");
    FAIL() << "accepted";
  } catch (const sim::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("overflow.json: not valid JSON"), std::string::npos)
        << e.what();
  }
}

// param_file: PayloadReader::integer read an unsigned value above 2^63 as long long, so
// 18446744073709551611 wrapped to -5 and passed a range check of [-5, 5].
TEST(FuzzRegression, PayloadIntegerAbove63BitsIsOutOfRange) {
  const nlohmann::json payload = nlohmann::json::parse(R"({"big": 18446744073709551611, "n": -5})");
  const codegen::PayloadReader r(payload, "payload");
  EXPECT_EQ(r.integer("n", -5, 5), -5);
  try {
    (void)r.integer("big", -5, 5);
    FAIL() << "accepted";
  } catch (const codegen::ParamFileError& e) {
    EXPECT_STREQ(e.what(), "payload.big = 18446744073709551611 out of range [-5, 5]");
  }
}

}  // namespace
}  // namespace needle
