// Fuzz target: codegen/param_file's envelope reader and PayloadReader. A parse either throws
// ParamFileError naming the file, or returns a document of the expected format, a supported
// version and an object payload that re-writes and re-reads to the same payload. PayloadReader
// returns only values of the requested type inside the requested range, equal to the file's.
//
// A random mutation almost never keeps the CRC-32 right, so the target also re-seals the input
// (recomputes the checksum of its payload) and reads that too: the fuzzer reaches the checks
// behind the checksum and the typed accessors.
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "codegen/param_file/param_file.hpp"
#include "tests/fuzz/fuzz_check.hpp"
#include "tests/fuzz/fuzz_targets.hpp"

namespace needle::fuzz {
namespace {

using nlohmann::json;
constexpr const char* kSource = "fuzz.json";
constexpr const char* kFormat = "needle.fuzz";
constexpr int kMinVersion = 1;
constexpr int kMaxVersion = 3;
constexpr int kMaxDepth = 4;
constexpr std::size_t kMaxKeys = 16;

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.rfind(prefix, 0) == 0;
}

// The file's integer equals `x` (nlohmann's own == folds unsigned values onto signed ones).
bool same_integer(const json& v, int x) {
  if (v.is_number_unsigned())
    return x >= 0 && v.get<std::uint64_t>() == static_cast<std::uint64_t>(x);
  return v.get<std::int64_t>() == x;
}

// Calls every accessor on every key; only ParamFileError may come out, and what comes back keeps
// the accessor's promise.
void walk(const codegen::PayloadReader& r, const json& object, int depth) {
  std::size_t keys = 0;
  for (auto it = object.begin(); it != object.end() && keys < kMaxKeys; ++it, ++keys) {
    const std::string& key = it.key();
    const json& v = it.value();
    NEEDLE_FUZZ_CHECK(r.has(key));
    try {
      const double x = r.number(key, -10.0, 10.0);
      NEEDLE_FUZZ_CHECK(v.is_number() && x >= -10.0 && x <= 10.0 && x == v.get<double>());
    } catch (const codegen::ParamFileError&) {
    }
    try {
      const int x = r.integer(key, -5, 5);
      NEEDLE_FUZZ_CHECK(v.is_number_integer() && x >= -5 && x <= 5 && same_integer(v, x));
    } catch (const codegen::ParamFileError&) {
    }
    try {
      const std::string s = r.text(key);
      NEEDLE_FUZZ_CHECK(v.is_string() && s == v.get<std::string>());
    } catch (const codegen::ParamFileError&) {
    }
    try {
      const bool b = r.boolean(key);
      NEEDLE_FUZZ_CHECK(v.is_boolean() && b == v.get<bool>());
    } catch (const codegen::ParamFileError&) {
    }
    if (depth >= kMaxDepth) continue;
    try {
      const codegen::PayloadReader child = r.object(key);
      NEEDLE_FUZZ_CHECK(v.is_object() && child.path() == r.path() + "." + key);
      walk(child, v, depth + 1);
    } catch (const codegen::ParamFileError&) {
    }
    try {
      const std::size_t n = r.array_size(key);
      NEEDLE_FUZZ_CHECK(v.is_array() && n == v.size());
      for (std::size_t i = 0; i < n && i < kMaxKeys; ++i) {
        try {
          const codegen::PayloadReader element = r.element(key, i, static_cast<long>(n));
          NEEDLE_FUZZ_CHECK(v[i].is_object());
          walk(element, v[i], depth + 1);
        } catch (const codegen::ParamFileError&) {
          NEEDLE_FUZZ_CHECK(!v[i].is_object());
        }
      }
      bool wrong_size_refused = false;
      try {
        (void)r.element(key, 0, static_cast<long>(n) + 1);
      } catch (const codegen::ParamFileError&) {
        wrong_size_refused = true;
      }
      NEEDLE_FUZZ_CHECK(wrong_size_refused);
    } catch (const codegen::ParamFileError&) {
      NEEDLE_FUZZ_CHECK(!v.is_array());
    }
  }
}

// Returns true when the text was accepted.
bool read_document(const std::string& text) {
  codegen::ParamDocument doc;
  try {
    doc = codegen::parse_param_document(text, kSource, kFormat, kMinVersion, kMaxVersion);
  } catch (const codegen::ParamFileError& e) {
    // Any other exception type escapes and counts as a crash: the API promises ParamFileError.
    NEEDLE_FUZZ_CHECK(starts_with(e.what(), std::string(kSource) + ": "));
    return false;
  }
  NEEDLE_FUZZ_CHECK(doc.format == kFormat);
  NEEDLE_FUZZ_CHECK(doc.version >= kMinVersion && doc.version <= kMaxVersion);
  NEEDLE_FUZZ_CHECK(doc.payload.is_object());

  // Written again (as write_param_file does) it reads back to the same payload.
  const json rewritten = codegen::make_param_document(doc.format, doc.version, doc.payload);
  const codegen::ParamDocument back = codegen::parse_param_document(
      rewritten.dump(2), "rewritten", kFormat, kMinVersion, kMaxVersion);
  NEEDLE_FUZZ_CHECK(back.version == doc.version && back.payload == doc.payload);
  NEEDLE_FUZZ_CHECK(codegen::canonical_payload(back.payload) ==
                    codegen::canonical_payload(doc.payload));

  walk(codegen::PayloadReader(doc.payload, "payload"), doc.payload, 0);
  return true;
}

}  // namespace

int param_file(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const bool accepted = read_document(text);

  // Re-seal: same envelope, checksum recomputed. A payload changed after sealing is refused.
  json doc = json::parse(text, nullptr, false);
  if (doc.is_discarded() || !doc.is_object() || !doc.contains("payload") ||
      !doc["payload"].is_object())
    return 0;
  if (!doc.contains("checksum") || !doc["checksum"].is_object()) return 0;
  const std::string crc = codegen::canonical_payload(doc["payload"]);
  char hex[9];
  std::snprintf(hex, sizeof hex, "%08x", static_cast<unsigned>(codegen::crc32(crc)));
  const bool checksum_was_right =
      doc["checksum"].contains("value") && doc["checksum"]["value"] == hex;
  doc["checksum"]["value"] = hex;
  const bool sealed_accepted = read_document(doc.dump());
  if (checksum_was_right) NEEDLE_FUZZ_CHECK(sealed_accepted == accepted);
  if (sealed_accepted && !doc["payload"].contains("fuzz_tamper")) {
    doc["payload"]["fuzz_tamper"] = 1;
    NEEDLE_FUZZ_CHECK(!read_document(doc.dump()));
  }
  return 0;
}

}  // namespace needle::fuzz
