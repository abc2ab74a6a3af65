#include "codegen/trace/trace.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <istream>
#include <ostream>
#include <sstream>

namespace needle::codegen {
namespace {

constexpr const char* kAxisNames[6] = {"x_mm", "y_mm", "z_mm", "a_deg", "b_deg", "c_deg"};
constexpr int kTimeColumn = 6;  // index used for t_s in the column map

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string::npos) return "";
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(trim(field));
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

// A field as shown in an error message: at most 40 characters (a broken line can be megabytes).
std::string shown(const std::string& text) {
  constexpr std::size_t kShown = 40;
  if (text.size() <= kShown) return text;
  return text.substr(0, kShown) + "... (" + std::to_string(text.size()) + " bytes)";
}

double parse_number(const std::string& text, const std::string& source, int line,
                    const std::string& column) {
  double value = 0.0;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  const auto result = std::from_chars(begin, end, value);
  if (text.empty() || result.ec != std::errc() || result.ptr != end) {
    throw TraceError(source, line, "column " + column + ": '" + shown(text) + "' is not a number");
  }
  if (!std::isfinite(value))
    throw TraceError(source, line, "column " + column + ": value is not finite");
  return value;
}

std::string shortest(double v) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, result.ptr);
}

}  // namespace

double Trace::value(std::size_t row, int axis) const {
  return axis < 3 ? position_mm[row][static_cast<std::size_t>(axis)]
                  : abc_deg[row][static_cast<std::size_t>(axis - 3)];
}

const char* Trace::axis_name(int axis) { return axis >= 0 && axis < 6 ? kAxisNames[axis] : "?"; }

TraceError::TraceError(const std::string& source, int line, const std::string& what)
    : std::runtime_error(source + ":" + std::to_string(line) + ": " + what), line_(line) {}

Trace parse_trace(std::istream& in, const std::string& source_name) {
  Trace trace;
  std::vector<int> column_of_field;  // field index -> 0..5 axis, kTimeColumn for t_s
  std::string raw;
  int line = 0;
  bool have_header = false;
  while (std::getline(in, raw)) {
    ++line;
    const std::string text = trim(raw);
    if (text.empty()) continue;
    if (text[0] == '#') {
      trace.comments.push_back(trim(text.substr(1)));
      continue;
    }
    const std::vector<std::string> fields = split_fields(text);
    if (!have_header) {
      bool seen[7] = {false, false, false, false, false, false, false};
      for (const std::string& name : fields) {
        int column = -1;
        if (name == "t_s") column = kTimeColumn;
        for (int a = 0; a < 6; ++a)
          if (name == kAxisNames[a]) column = a;
        if (column < 0)
          throw TraceError(source_name, line,
                           "bad header: unknown column '" + shown(name) +
                               "' (expected t_s,x_mm,y_mm,z_mm[,a_deg,b_deg,c_deg])");
        if (seen[column])
          throw TraceError(source_name, line, "bad header: column '" + shown(name) + "' twice");
        seen[column] = true;
        column_of_field.push_back(column);
      }
      if (!seen[kTimeColumn] || !seen[0] || !seen[1] || !seen[2]) {
        throw TraceError(source_name, line, "bad header: t_s, x_mm, y_mm and z_mm are required");
      }
      const int angles =
          static_cast<int>(seen[3]) + static_cast<int>(seen[4]) + static_cast<int>(seen[5]);
      if (angles != 0 && angles != 3)
        throw TraceError(source_name, line, "bad header: a_deg, b_deg, c_deg come together");
      trace.has_angles = angles == 3;
      have_header = true;
      continue;
    }
    if (fields.size() != column_of_field.size()) {
      throw TraceError(source_name, line,
                       "expected " + std::to_string(column_of_field.size()) + " fields, found " +
                           std::to_string(fields.size()));
    }
    double t = 0.0;
    std::array<double, 3> position{};
    std::array<double, 3> abc{};
    for (std::size_t f = 0; f < fields.size(); ++f) {
      const int column = column_of_field[f];
      const double v = parse_number(fields[f], source_name, line,
                                    column == kTimeColumn ? "t_s" : kAxisNames[column]);
      if (column == kTimeColumn)
        t = v;
      else if (column < 3)
        position[static_cast<std::size_t>(column)] = v;
      else
        abc[static_cast<std::size_t>(column - 3)] = v;
    }
    if (!trace.t_s.empty() && !(t > trace.t_s.back())) {
      throw TraceError(source_name, line,
                       "time " + shortest(t) + " s does not increase (previous " +
                           shortest(trace.t_s.back()) + " s)");
    }
    trace.t_s.push_back(t);
    trace.position_mm.push_back(position);
    if (trace.has_angles) trace.abc_deg.push_back(abc);
  }
  if (!have_header) throw TraceError(source_name, line, "no header line");
  return trace;
}

Trace read_trace(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw TraceError(path, 0, "cannot open trace file");
  return parse_trace(in, path);
}

void write_trace(const Trace& trace, std::ostream& out) {
  for (const std::string& c : trace.comments) out << "# " << c << '\n';
  out << "t_s,x_mm,y_mm,z_mm" << (trace.has_angles ? ",a_deg,b_deg,c_deg" : "") << '\n';
  for (std::size_t i = 0; i < trace.size(); ++i) {
    out << shortest(trace.t_s[i]);
    for (int a = 0; a < trace.axis_count(); ++a) out << ',' << shortest(trace.value(i, a));
    out << '\n';
  }
}

void write_trace_file(const Trace& trace, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write trace file");
  write_trace(trace, out);
  if (!out) throw std::runtime_error(path + ": write failed");
}

}  // namespace needle::codegen
