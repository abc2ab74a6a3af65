#pragma once
// Versioned, checksummed parameter files (host side), independent of what they carry:
//
//   {"format": "<name>", "version": <int>, "payload": {...},
//    "checksum": {"algorithm": "crc32", "value": "<8 hex digits>"}}
//
// The CRC-32 (IEEE 802.3) covers the canonical payload text: nlohmann::json's compact dump,
// keys sorted, shortest round-trip numbers. Re-indenting the file keeps it valid; changing a
// value does not. Reading checks existence, JSON syntax (a truncated file fails here), the
// envelope fields, format name, version and checksum; PayloadReader checks fields and ranges.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <string_view>

namespace needle::codegen {

class ParamFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ParamDocument {
  std::string format;
  int version = 0;
  nlohmann::json payload;
};

// Limits checked before parsing (the JSON library recurses per nesting level, so a deeply nested
// file would exhaust the stack): the largest planned path file is a few MB, the deepest
// payload 4 levels.
inline constexpr std::size_t kMaxParamFileBytes = 64u << 20;
inline constexpr int kMaxParamFileNesting = 32;

std::uint32_t crc32(std::string_view bytes);
std::string canonical_payload(const nlohmann::json& payload);

// The whole file as JSON (envelope + checksum).
nlohmann::json make_param_document(const std::string& format, int version,
                                   const nlohmann::json& payload);
void write_param_file(const std::string& path, const std::string& format, int version,
                      const nlohmann::json& payload);

// Parses and verifies. The format must equal expected_format and the version lie in
// [min_version, max_version] (read at 64 bits). Size and nesting limits are checked first.
// Errors name the file.
ParamDocument parse_param_document(const std::string& text, const std::string& source,
                                   const std::string& expected_format, int min_version,
                                   int max_version);
ParamDocument read_param_file(const std::string& path, const std::string& expected_format,
                              int min_version, int max_version);

// Typed access to payload fields with range checks; errors carry the field's path
// ("payload.axes[2].period_s").
class PayloadReader {
 public:
  PayloadReader(const nlohmann::json& object, std::string path);
  double number(const std::string& key, double min, double max) const;
  int integer(const std::string& key, int min, int max) const;
  std::string text(const std::string& key) const;
  bool boolean(const std::string& key) const;
  bool has(const std::string& key) const;
  PayloadReader object(const std::string& key) const;
  // Element i of array `key`, which must have exactly `expected_size` elements (or any size if <
  // 0).
  PayloadReader element(const std::string& key, std::size_t i, long expected_size) const;
  std::size_t array_size(const std::string& key) const;
  const std::string& path() const { return path_; }

 private:
  const nlohmann::json& field(const std::string& key) const;
  const nlohmann::json& object_;
  std::string path_;
};

}  // namespace needle::codegen
