#pragma once
// The project's motion trace: CSV with a header, '#' comment lines and blank lines allowed.
// Columns t_s, x_mm, y_mm, z_mm and, optionally, all three of a_deg, b_deg, c_deg (KUKA A, B, C),
// in any order. Rows may be irregularly spaced and have gaps; time must strictly increase.
// Every tool that reads or writes motion uses this reader and writer.
#include <array>
#include <cstddef>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

namespace needle::codegen {

struct Trace {
  bool has_angles = false;
  std::vector<double> t_s;
  std::vector<std::array<double, 3>> position_mm;
  std::vector<std::array<double, 3>> abc_deg;  // empty unless has_angles
  std::vector<std::string> comments;           // comment lines, without '#', in file order

  std::size_t size() const { return t_s.size(); }
  // Axis i of a row: 0..2 position (mm), 3..5 angles (deg).
  double value(std::size_t row, int axis) const;
  int axis_count() const { return has_angles ? 6 : 3; }
  static const char* axis_name(int axis);  // "x_mm", ..., "c_deg"
};

// Malformed input: the message names the source and the line.
class TraceError : public std::runtime_error {
 public:
  TraceError(const std::string& source, int line, const std::string& what);
  int line() const { return line_; }

 private:
  int line_;
};

Trace parse_trace(std::istream& in, const std::string& source_name);
Trace read_trace(const std::string& path);

// Writes the header for the trace's columns and shortest round-trip numbers.
void write_trace(const Trace& trace, std::ostream& out);
void write_trace_file(const Trace& trace, const std::string& path);

}  // namespace needle::codegen
