#include "hal/port/candump_log.hpp"

#include <cinttypes>
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace needle::hal {

std::string format_candump_line(std::int64_t timestamp_us, const std::string& interface,
                                const can::CanFrame& frame) {
  const std::int64_t seconds =
      timestamp_us >= 0 ? timestamp_us / 1000000 : -((-timestamp_us + 999999) / 1000000);
  const std::int64_t micros = timestamp_us - seconds * 1000000;
  char head[64];
  std::snprintf(head, sizeof head, "(%010" PRId64 ".%06" PRId64 ") ", seconds, micros);
  std::string line = head;
  line += interface;
  char id[8];
  std::snprintf(id, sizeof id, " %03X#", static_cast<unsigned>(frame.id & can::kMaxStandardId));
  line += id;
  static const char* kHex = "0123456789ABCDEF";
  for (std::uint8_t i = 0; i < frame.length && i < can::kMaxDataLength; ++i) {
    line += kHex[frame.data[i] >> 4];
    line += kHex[frame.data[i] & 0x0F];
  }
  return line;
}

bool parse_candump_line(const std::string& line, std::int64_t& timestamp_us, std::string& interface,
                        can::CanFrame& frame) {
  long long seconds = 0, micros = 0;
  char iface[32] = {0};
  char payload[64] = {0};
  int consumed = 0;
  if (std::sscanf(line.c_str(), "(%lld.%6lld) %31s %63s%n", &seconds, &micros, iface, payload,
                  &consumed) != 4)
    return false;
  if (static_cast<std::size_t>(consumed) != line.size()) return false;
  const std::string p = payload;
  const auto hash = p.find('#');
  if (hash != 3) return false;  // standard identifiers only
  auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
  };
  std::uint32_t id = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    const int h = hex(p[i]);
    if (h < 0) return false;
    id = id * 16 + static_cast<std::uint32_t>(h);
  }
  const std::string data = p.substr(4);
  if (data.size() % 2 != 0 || data.size() > 16 || id > can::kMaxStandardId) return false;
  can::CanFrame f;
  f.id = id;
  f.length = static_cast<std::uint8_t>(data.size() / 2);
  for (std::size_t i = 0; i < f.length; ++i) {
    const int hi = hex(data[2 * i]), lo = hex(data[2 * i + 1]);
    if (hi < 0 || lo < 0) return false;
    f.data[i] = static_cast<std::uint8_t>(hi * 16 + lo);
  }
  timestamp_us = seconds * 1000000 + micros;
  interface = iface;
  frame = f;
  return true;
}

CandumpLogPort::CandumpLogPort(hal::CanPort& inner, const std::string& path, std::string interface,
                               std::function<std::int64_t()> clock_us)
    : inner_(inner), interface_(std::move(interface)), clock_us_(std::move(clock_us)) {
  auto file = std::make_unique<std::ofstream>(path);
  if (!*file) throw std::runtime_error(path + ": cannot open the candump log for writing");
  out_ = std::move(file);
  if (!clock_us_) throw std::invalid_argument("candump log: a clock is required");
}

CandumpLogPort::~CandumpLogPort() { flush(); }

void CandumpLogPort::log(const can::CanFrame& frame, std::int64_t timestamp_us) {
  *out_ << format_candump_line(timestamp_us, interface_, frame) << '\n';
  ++lines_;
}

void CandumpLogPort::flush() { out_->flush(); }

hal::SendResult CandumpLogPort::send(const can::CanFrame& frame) {
  const hal::SendResult r = inner_.send(frame);
  if (r == hal::SendResult::kSent) log(frame, clock_us_());
  return r;
}

bool CandumpLogPort::receive(hal::ReceivedFrame& out) {
  if (!inner_.receive(out)) return false;
  log(out.frame, receive_stamps_ && out.timestamp_ns != 0 ? out.timestamp_ns / 1000 : clock_us_());
  return true;
}

}  // namespace needle::hal
