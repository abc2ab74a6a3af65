#include "tests/hal/dbc_parser.hpp"

#include <fstream>
#include <regex>

namespace needle::test {

const DbcSignal* DbcMessage::signal(const std::string& wanted) const {
  for (const DbcSignal& s : signals)
    if (s.name == wanted) return &s;
  return nullptr;
}

DbcFile parse_dbc_file(const std::string& path) {
  DbcFile dbc;
  std::ifstream in(path);
  if (!in) {
    dbc.errors.push_back("cannot open " + path);
    return dbc;
  }
  const std::regex message_re(R"(^BO_\s+(\d+)\s+(\w+)\s*:\s*(\d+)\s+(\w+)\s*$)");
  const std::regex signal_re(R"(^\s+SG_\s+(\w+)\s*:\s*(\d+)\|(\d+)@([01])([+-])\s*)"
                             R"(\(([^,]+),([^)]+)\)\s*\[([^|]+)\|([^\]]+)\]\s*\"([^\"]*)\".*$)");
  const std::regex comment_re(R"(^CM_ SG_\s+(\d+)\s+(\w+)\s+\"([^\"]*)\"\s*;\s*$)");
  std::string line;
  DbcMessage* current = nullptr;
  while (std::getline(in, line)) {
    std::smatch m;
    if (line.rfind("BO_ ", 0) == 0) {
      if (!std::regex_match(line, m, message_re)) {
        dbc.errors.push_back(line);
        current = nullptr;
        continue;
      }
      DbcMessage message;
      message.id = static_cast<std::uint32_t>(std::stoul(m[1]));
      message.name = m[2];
      message.length = std::stoi(m[3]);
      message.sender = m[4];
      current = &(dbc.messages[message.id] = message);
    } else if (line.rfind("CM_ SG_ ", 0) == 0) {
      if (!std::regex_match(line, m, comment_re)) {
        dbc.errors.push_back(line);
        continue;
      }
      dbc.signal_comments[static_cast<std::uint32_t>(std::stoul(m[1]))][m[2]] = m[3];
    } else if (line.find("SG_ ") != std::string::npos) {
      if (current == nullptr || !std::regex_match(line, m, signal_re)) {
        dbc.errors.push_back(line);
        continue;
      }
      DbcSignal s;
      s.name = m[1];
      s.start_bit = std::stoi(m[2]);
      s.length = std::stoi(m[3]);
      s.little_endian = m[4] == "1";
      s.is_signed = m[5] == "-";
      s.factor = std::stod(m[6]);
      s.offset = std::stod(m[7]);
      s.minimum = std::stod(m[8]);
      s.maximum = std::stod(m[9]);
      s.unit = m[10];
      current->signals.push_back(s);
    } else if (line.empty()) {
      current = nullptr;
    }
  }
  return dbc;
}

std::int64_t dbc_raw(const DbcSignal& s, const can::CanFrame& frame) {
  std::uint64_t payload = 0;
  for (int i = 0; i < 8; ++i)
    payload |= static_cast<std::uint64_t>(frame.data[static_cast<std::size_t>(i)]) << (8 * i);
  const std::uint64_t mask = s.length >= 64 ? ~0ULL : ((1ULL << s.length) - 1);
  std::uint64_t raw = (payload >> s.start_bit) & mask;  // Intel byte order only
  if (s.is_signed && s.length < 64 && (raw >> (s.length - 1)) != 0) raw |= ~mask;
  return static_cast<std::int64_t>(raw);
}

double dbc_physical(const DbcSignal& s, const can::CanFrame& frame) {
  return static_cast<double>(dbc_raw(s, frame)) * s.factor + s.offset;
}

std::optional<std::map<std::string, double>> dbc_decode(const DbcFile& dbc,
                                                        const can::CanFrame& frame) {
  const auto it = dbc.messages.find(frame.id);
  if (it == dbc.messages.end() || it->second.length != frame.length) return std::nullopt;
  std::map<std::string, double> values;
  for (const DbcSignal& s : it->second.signals) {
    if (!s.little_endian || s.start_bit + s.length > 8 * frame.length) return std::nullopt;
    values[s.name] = dbc_physical(s, frame);
  }
  return values;
}

bool parse_candump_line(const std::string& line, double& time_s, std::string& interface,
                        can::CanFrame& frame) {
  static const std::regex re(R"(^\((\d+\.\d+)\)\s+(\S+)\s+([0-9A-Fa-f]{3})#([0-9A-Fa-f]*)\s*$)");
  std::smatch m;
  if (!std::regex_match(line, m, re)) return false;
  const std::string data = m[4];
  if (data.size() % 2 != 0 || data.size() > 16) return false;
  time_s = std::stod(m[1]);
  interface = m[2];
  frame = can::CanFrame{};
  frame.id = static_cast<std::uint32_t>(std::stoul(m[3], nullptr, 16));
  frame.length = static_cast<std::uint8_t>(data.size() / 2);
  for (std::size_t i = 0; i < data.size() / 2; ++i) {
    frame.data[i] = static_cast<std::uint8_t>(std::stoul(data.substr(2 * i, 2), nullptr, 16));
  }
  return true;
}

}  // namespace needle::test
