// Fuzz target: codegen/trace's reader on arbitrary text. A parse either throws TraceError naming
// the source and a line, or returns a trace that keeps the reader's promises (consistent column
// sizes, finite values, strictly increasing time) and that the writer round-trips exactly.
#include <cmath>
#include <sstream>
#include <string>

#include "codegen/trace/trace.hpp"
#include "tests/fuzz/fuzz_check.hpp"
#include "tests/fuzz/fuzz_targets.hpp"

namespace needle::fuzz {
namespace {

constexpr const char* kSource = "fuzz.csv";

void check_trace(const codegen::Trace& t) {
  NEEDLE_FUZZ_CHECK(t.position_mm.size() == t.t_s.size());
  NEEDLE_FUZZ_CHECK(t.abc_deg.size() == (t.has_angles ? t.t_s.size() : 0));
  NEEDLE_FUZZ_CHECK(t.axis_count() == (t.has_angles ? 6 : 3));
  for (std::size_t i = 0; i < t.size(); ++i) {
    NEEDLE_FUZZ_CHECK(std::isfinite(t.t_s[i]));
    if (i > 0) NEEDLE_FUZZ_CHECK(t.t_s[i] > t.t_s[i - 1]);
    for (int a = 0; a < t.axis_count(); ++a) NEEDLE_FUZZ_CHECK(std::isfinite(t.value(i, a)));
  }
}

}  // namespace

int trace(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::istringstream in(text);
  codegen::Trace parsed;
  try {
    parsed = codegen::parse_trace(in, kSource);
  } catch (const codegen::TraceError& e) {
    // Any other exception type escapes and counts as a crash: malformed input is a TraceError.
    NEEDLE_FUZZ_CHECK(e.line() >= 0);
    NEEDLE_FUZZ_CHECK(std::string(e.what()).rfind(std::string(kSource) + ":", 0) == 0);
    return 0;
  }
  check_trace(parsed);

  // The writer's output reads back to the same trace (shortest round-trip numbers).
  std::ostringstream out;
  codegen::write_trace(parsed, out);
  std::istringstream again(out.str());
  const codegen::Trace back = codegen::parse_trace(again, "rewritten");
  NEEDLE_FUZZ_CHECK(back.has_angles == parsed.has_angles);
  NEEDLE_FUZZ_CHECK(back.t_s == parsed.t_s);
  NEEDLE_FUZZ_CHECK(back.position_mm == parsed.position_mm);
  NEEDLE_FUZZ_CHECK(back.abc_deg == parsed.abc_deg);
  NEEDLE_FUZZ_CHECK(back.comments == parsed.comments);
  return 0;
}

}  // namespace needle::fuzz
