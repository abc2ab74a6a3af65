#include "codegen/param_file/param_file.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

namespace needle::codegen {
namespace {

constexpr const char* kChecksumAlgorithm = "crc32";

std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k)
      c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;  // reflected IEEE polynomial
    table[i] = c;
  }
  return table;
}

std::string hex8(std::uint32_t v) {
  char buffer[9];
  std::snprintf(buffer, sizeof buffer, "%08x", v);
  return buffer;
}

}  // namespace

std::uint32_t crc32(std::string_view bytes) {
  static const std::array<std::uint32_t, 256> table = make_crc_table();
  std::uint32_t c = 0xFFFFFFFFu;
  for (unsigned char b : bytes) c = table[(c ^ b) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::string canonical_payload(const nlohmann::json& payload) { return payload.dump(); }

nlohmann::json make_param_document(const std::string& format, int version,
                                   const nlohmann::json& payload) {
  if (!payload.is_object()) throw ParamFileError("parameter payload must be a JSON object");
  nlohmann::json doc;
  doc["format"] = format;
  doc["version"] = version;
  doc["payload"] = payload;
  doc["checksum"] = {{"algorithm", kChecksumAlgorithm},
                     {"value", hex8(crc32(canonical_payload(payload)))}};
  return doc;
}

void write_param_file(const std::string& path, const std::string& format, int version,
                      const nlohmann::json& payload) {
  const nlohmann::json doc = make_param_document(format, version, payload);
  std::ofstream out(path);
  if (!out) throw ParamFileError(path + ": cannot write parameter file");
  out << doc.dump(2) << '\n';
  if (!out) throw ParamFileError(path + ": write failed");
}

void check_size_and_nesting(const std::string& text, const std::string& source) {
  if (text.size() > kMaxParamFileBytes) {
    throw ParamFileError(source + ": " + std::to_string(text.size()) +
                         " bytes, more than a parameter file may have (" +
                         std::to_string(kMaxParamFileBytes) + ")");
  }
  // Depth of {} and [] outside strings, before parsing: the JSON library recurses per level.
  int depth = 0;
  bool in_string = false, escaped = false;
  for (const char c : text) {
    if (in_string) {
      if (escaped)
        escaped = false;
      else if (c == '\\')
        escaped = true;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"')
      in_string = true;
    else if (c == '{' || c == '[') {
      if (++depth > kMaxParamFileNesting) {
        throw ParamFileError(source + ": nested deeper than " +
                             std::to_string(kMaxParamFileNesting) +
                             " levels: not a parameter file");
      }
    } else if (c == '}' || c == ']') {
      --depth;
    }
  }
}

ParamDocument parse_param_document(const std::string& text, const std::string& source,
                                   const std::string& expected_format, int min_version,
                                   int max_version) {
  check_size_and_nesting(text, source);
  nlohmann::json doc = nlohmann::json::parse(text, nullptr, false);
  if (doc.is_discarded())
    throw ParamFileError(source + ": not valid JSON (truncated or corrupted file?)");
  if (!doc.is_object()) throw ParamFileError(source + ": top level must be a JSON object");
  for (const char* key : {"format", "version", "payload", "checksum"}) {
    if (!doc.contains(key)) throw ParamFileError(source + ": missing field '" + key + "'");
  }
  if (!doc["format"].is_string()) throw ParamFileError(source + ": 'format' must be a string");
  ParamDocument out;
  out.format = doc["format"].get<std::string>();
  if (out.format != expected_format) {
    throw ParamFileError(source + ": format '" + out.format + "', expected '" + expected_format +
                         "'");
  }
  const nlohmann::json& version = doc["version"];
  if (!version.is_number_integer()) throw ParamFileError(source + ": 'version' must be an integer");
  // Read at 64 bits and range-checked there: get<int> would read 4294967297 as 1.
  const bool in_range =
      version.is_number_unsigned()
          ? version.get<std::uint64_t>() <= static_cast<std::uint64_t>(max_version) &&
                version.get<std::uint64_t>() >= static_cast<std::uint64_t>(std::max(min_version, 0))
          : version.get<std::int64_t>() >= min_version &&
                version.get<std::int64_t>() <= max_version;
  if (!in_range) {
    throw ParamFileError(source + ": version " + version.dump() +
                         " not supported (this build reads " + std::to_string(min_version) + ".." +
                         std::to_string(max_version) + ")");
  }
  out.version = static_cast<int>(version.get<std::int64_t>());
  const nlohmann::json& checksum = doc["checksum"];
  if (!checksum.is_object() || !checksum.contains("algorithm") || !checksum.contains("value") ||
      !checksum["algorithm"].is_string() || !checksum["value"].is_string()) {
    throw ParamFileError(source +
                         ": 'checksum' must be {\"algorithm\": \"crc32\", \"value\": \"<hex>\"}");
  }
  if (checksum["algorithm"].get<std::string>() != kChecksumAlgorithm) {
    throw ParamFileError(source + ": unknown checksum algorithm '" +
                         checksum["algorithm"].get<std::string>() + "'");
  }
  if (!doc["payload"].is_object())
    throw ParamFileError(source + ": 'payload' must be a JSON object");
  const std::string computed = hex8(crc32(canonical_payload(doc["payload"])));
  if (computed != checksum["value"].get<std::string>()) {
    throw ParamFileError(source + ": checksum mismatch (file says " +
                         checksum["value"].get<std::string>() + ", payload gives " + computed +
                         "): the payload was changed or damaged");
  }
  out.payload = std::move(doc["payload"]);
  return out;
}

ParamDocument read_param_file(const std::string& path, const std::string& expected_format,
                              int min_version, int max_version) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw ParamFileError(path + ": cannot open parameter file");
  const std::streamoff bytes = in.tellg();
  if (bytes > static_cast<std::streamoff>(kMaxParamFileBytes)) {
    throw ParamFileError(path + ": " + std::to_string(bytes) +
                         " bytes, more than a parameter file may have (" +
                         std::to_string(kMaxParamFileBytes) + ")");
  }
  in.seekg(0);
  std::ostringstream text;
  text << in.rdbuf();
  return parse_param_document(text.str(), path, expected_format, min_version, max_version);
}

PayloadReader::PayloadReader(const nlohmann::json& object, std::string path)
    : object_(object), path_(std::move(path)) {
  if (!object_.is_object()) throw ParamFileError(path_ + " must be an object");
}

bool PayloadReader::has(const std::string& key) const { return object_.contains(key); }

const nlohmann::json& PayloadReader::field(const std::string& key) const {
  if (!object_.contains(key)) throw ParamFileError("missing field " + path_ + "." + key);
  return object_.at(key);
}

double PayloadReader::number(const std::string& key, double min, double max) const {
  const nlohmann::json& v = field(key);
  if (!v.is_number()) throw ParamFileError(path_ + "." + key + " must be a number");
  const double x = v.get<double>();
  if (!std::isfinite(x) || x < min || x > max) {
    std::ostringstream m;
    m << path_ << "." << key << " = " << x << " out of range [" << min << ", " << max << "]";
    throw ParamFileError(m.str());
  }
  return x;
}

int PayloadReader::integer(const std::string& key, int min, int max) const {
  const nlohmann::json& v = field(key);
  if (!v.is_number_integer()) throw ParamFileError(path_ + "." + key + " must be an integer");
  // An unsigned value above the long long range would wrap to a negative, possibly in-range,
  // number.
  const bool above_long_long =
      v.is_number_unsigned() &&
      v.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<long long>::max());
  const long long x = above_long_long ? std::numeric_limits<long long>::max() : v.get<long long>();
  if (above_long_long || x < min || x > max) {
    throw ParamFileError(path_ + "." + key + " = " + v.dump() + " out of range [" +
                         std::to_string(min) + ", " + std::to_string(max) + "]");
  }
  return static_cast<int>(x);
}

std::string PayloadReader::text(const std::string& key) const {
  const nlohmann::json& v = field(key);
  if (!v.is_string()) throw ParamFileError(path_ + "." + key + " must be a string");
  return v.get<std::string>();
}

bool PayloadReader::boolean(const std::string& key) const {
  const nlohmann::json& v = field(key);
  if (!v.is_boolean()) throw ParamFileError(path_ + "." + key + " must be true or false");
  return v.get<bool>();
}

PayloadReader PayloadReader::object(const std::string& key) const {
  return PayloadReader(field(key), path_ + "." + key);
}

std::size_t PayloadReader::array_size(const std::string& key) const {
  const nlohmann::json& v = field(key);
  if (!v.is_array()) throw ParamFileError(path_ + "." + key + " must be an array");
  return v.size();
}

PayloadReader PayloadReader::element(const std::string& key, std::size_t i,
                                     long expected_size) const {
  const std::size_t n = array_size(key);
  if (expected_size >= 0 && n != static_cast<std::size_t>(expected_size)) {
    throw ParamFileError(path_ + "." + key + " has " + std::to_string(n) + " elements, expected " +
                         std::to_string(expected_size));
  }
  if (i >= n)
    throw ParamFileError(path_ + "." + key + "[" + std::to_string(i) + "] does not exist");
  return PayloadReader(field(key)[i], path_ + "." + key + "[" + std::to_string(i) + "]");
}

}  // namespace needle::codegen
