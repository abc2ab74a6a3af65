#pragma once
// A small, independent reader of DBC files (messages and little-endian signals; enough for the
// needle bus), so tests can decode frames the way standard CAN tools would, without our codec.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "firmware/can/can_frame.hpp"

namespace needle::test {

struct DbcSignal {
  std::string name;
  int start_bit = 0;
  int length = 0;
  bool little_endian = true;
  bool is_signed = false;
  double factor = 1.0, offset = 0.0, minimum = 0.0, maximum = 0.0;
  std::string unit;
};

struct DbcMessage {
  std::uint32_t id = 0;
  std::string name;
  int length = 0;
  std::string sender;
  std::vector<DbcSignal> signals;
  const DbcSignal* signal(const std::string& name) const;
};

struct DbcFile {
  std::map<std::uint32_t, DbcMessage> messages;
  std::vector<std::string> errors;  // lines that looked like BO_/SG_/CM_ SG_ but did not parse
  // Signal comments (CM_ SG_ id signal "text";) by identifier and signal name.
  std::map<std::uint32_t, std::map<std::string, std::string>> signal_comments;
};

DbcFile parse_dbc_file(const std::string& path);

// Raw integer of a signal (sign-extended) and its physical value.
std::int64_t dbc_raw(const DbcSignal& signal, const can::CanFrame& frame);
double dbc_physical(const DbcSignal& signal, const can::CanFrame& frame);

// Decodes every signal of the frame's message; nullopt if the DBC has no such id/length.
std::optional<std::map<std::string, double>> dbc_decode(const DbcFile& dbc,
                                                        const can::CanFrame& frame);

// One line of `candump -L`: "(1699999999.123456) vcan0 123#DEADBEEF".
bool parse_candump_line(const std::string& line, double& time_s, std::string& interface,
                        can::CanFrame& frame);

}  // namespace needle::test
