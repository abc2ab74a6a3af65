// The parameter file: round trip, CRC-32 check value, and clear errors for missing, truncated,
// tampered, wrong-format, wrong-version and out-of-range files.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "codegen/param_file/param_file.hpp"

namespace needle::codegen {
namespace {

const nlohmann::json kPayload = {{"window_samples", 200},
                                 {"period_s", 4.2150867817},
                                 {"name", "x_mm"},
                                 {"axes", {{{"c", 25.0}}, {{"c", 1.0 / 3.0}}}}};

std::string error_of(const std::string& text) {
  try {
    parse_param_document(text, "p.json", "needle.test", 1, 2);
  } catch (const ParamFileError& e) {
    return e.what();
  }
  return "";
}

TEST(ParamFile, Crc32HasTheStandardCheckValue) {
  EXPECT_EQ(crc32("123456789"), 0xCBF43926u);  // CRC-32/ISO-HDLC check value
  EXPECT_EQ(crc32(""), 0u);
}

TEST(ParamFile, RoundTripsThroughAFileAndSurvivesReformatting) {
  const std::string path = ::testing::TempDir() + "needle_param_file_test.json";
  write_param_file(path, "needle.test", 2, kPayload);
  const ParamDocument doc = read_param_file(path, "needle.test", 1, 2);
  EXPECT_EQ(doc.version, 2);
  EXPECT_EQ(doc.payload, kPayload);
  EXPECT_EQ(doc.payload["axes"][1]["c"].get<double>(), 1.0 / 3.0) << "numbers round-trip exactly";
  // Whitespace is not part of the checksum.
  const std::string compact = make_param_document("needle.test", 1, kPayload).dump();
  EXPECT_EQ(error_of(compact), "");
  std::remove(path.c_str());
}

TEST(ParamFile, RejectsBrokenFilesWithAClearMessage) {
  const std::string good = make_param_document("needle.test", 1, kPayload).dump(2);
  EXPECT_NE(error_of(good.substr(0, good.size() / 2)).find("not valid JSON"), std::string::npos);

  std::string tampered = good;
  tampered.replace(tampered.find("4.2150867817"), 12, "4.2150867818");
  EXPECT_NE(error_of(tampered).find("checksum mismatch"), std::string::npos) << error_of(tampered);

  nlohmann::json doc = nlohmann::json::parse(good);
  doc.erase("checksum");
  EXPECT_NE(error_of(doc.dump()).find("missing field 'checksum'"), std::string::npos);

  doc = nlohmann::json::parse(good);
  doc["format"] = "needle.other";
  EXPECT_NE(error_of(doc.dump()).find("expected 'needle.test'"), std::string::npos);

  const std::string future = make_param_document("needle.test", 3, kPayload).dump();
  EXPECT_NE(error_of(future).find("version 3 not supported"), std::string::npos);

  doc = nlohmann::json::parse(good);
  doc["checksum"]["algorithm"] = "md5";
  EXPECT_NE(error_of(doc.dump()).find("unknown checksum algorithm"), std::string::npos);

  EXPECT_NE(error_of("[1, 2]").find("top level"), std::string::npos);
  EXPECT_THROW(read_param_file("/nonexistent/p.json", "needle.test", 1, 1), ParamFileError);
  EXPECT_THROW(make_param_document("needle.test", 1, nlohmann::json::array()), ParamFileError);
}

// The version is read at 64 bits: 2^32 + 1 is not version 1.
TEST(ParamFile, RefusesAVersionBeyondThirtyTwoBits) {
  for (const char* v : {"4294967297", "18446744073709551615", "-4294967295"}) {
    nlohmann::json doc = make_param_document("needle.test", 1, kPayload);
    std::string text = doc.dump();
    text.replace(text.find("\"version\":1"), 11, std::string("\"version\":") + v);
    EXPECT_NE(error_of(text).find("not supported"), std::string::npos)
        << v << ": " << error_of(text);
  }
}

// A deeply nested file is refused before the (recursive) JSON library sees it: a clear error,
// no stack overflow. 200 kB nested 100 000 deep, inside the payload and at the top level.
TEST(ParamFile, RefusesDeepNestingAndOversizeBeforeParsing) {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  const std::string in_payload =
      "{\"format\":\"needle.test\",\"version\":1,\"payload\":{\"a\":" + deep +
      "},\"checksum\":{\"algorithm\":\"crc32\",\"value\":\"00000000\"}}";
  EXPECT_NE(error_of(in_payload).find("nested deeper than"), std::string::npos)
      << error_of(in_payload);
  EXPECT_NE(error_of(deep).find("nested deeper than"), std::string::npos);
  // Brackets inside strings are text, not nesting.
  nlohmann::json payload = kPayload;
  payload["note"] = std::string(1000, '[');
  EXPECT_EQ(error_of(make_param_document("needle.test", 1, payload).dump()), "");
  const std::string path = ::testing::TempDir() + "needle_param_file_big.json";
  {
    std::ofstream out(path);
    out << "{\"pad\":\"" << std::string(kMaxParamFileBytes, 'x') << "\"}";
  }
  try {
    read_param_file(path, "needle.test", 1, 2);
    ADD_FAILURE() << "an oversize file was read";
  } catch (const ParamFileError& e) {
    EXPECT_NE(std::string(e.what()).find("more than a parameter file may have"), std::string::npos)
        << e.what();
  }
  std::remove(path.c_str());
}

TEST(ParamFile, PayloadReaderChecksTypesAndRanges) {
  const PayloadReader r(kPayload, "payload");
  EXPECT_EQ(r.integer("window_samples", 2, 200), 200);
  EXPECT_DOUBLE_EQ(r.number("period_s", 1.0, 10.0), 4.2150867817);
  EXPECT_EQ(r.text("name"), "x_mm");
  EXPECT_DOUBLE_EQ(r.element("axes", 1, 2).number("c", 0.0, 1.0), 1.0 / 3.0);

  auto message = [](auto&& f) {
    try {
      f();
    } catch (const ParamFileError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(message([&] { r.integer("window_samples", 2, 199); }),
            "payload.window_samples = 200 out of range [2, 199]");
  EXPECT_NE(message([&] {
              r.number("period_s", 5.0, 10.0);
            }).find("payload.period_s = 4.21509 out of range"),
            std::string::npos);
  EXPECT_EQ(message([&] { r.number("missing", 0, 1); }), "missing field payload.missing");
  EXPECT_EQ(message([&] { r.number("name", 0, 1); }), "payload.name must be a number");
  EXPECT_EQ(message([&] { r.element("axes", 0, 6); }), "payload.axes has 2 elements, expected 6");
  EXPECT_EQ(message([&] { r.element("axes", 0, 2).number("c", 0.0, 1.0); }),
            "payload.axes[0].c = 25 out of range [0, 1]");
  EXPECT_EQ(message([&] { r.integer("period_s", 0, 10); }), "payload.period_s must be an integer");
}

}  // namespace
}  // namespace needle::codegen
