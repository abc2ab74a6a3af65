#pragma once
// Bus logs in the candump log format (`candump -L`, replayable with `canplayer -I FILE`):
//   (1700000000.123456) vcan0 181#0102030405060708
// one line per frame: time stamp in seconds with 6 decimals, interface, 3-digit hex identifier,
// '#', the data bytes as uppercase hex pairs (nothing for DLC 0).
// CandumpLogPort is a CanPort decorator that writes every frame sent and received through it.
#include <cstdint>
#include <functional>
#include <memory>
#include <ostream>
#include <string>

#include "hal/port/can_port.hpp"

namespace needle::hal {

std::string format_candump_line(std::int64_t timestamp_us, const std::string& interface,
                                const can::CanFrame& frame);
// Parses one line (for tests and replay tools); false on anything malformed.
bool parse_candump_line(const std::string& line, std::int64_t& timestamp_us, std::string& interface,
                        can::CanFrame& frame);

class CandumpLogPort final : public hal::CanPort {
 public:
  // clock_us: the stamp of every logged frame, sent or received (simulated time in lockstep, so
  // logs are reproducible; wall clock in real time). Throws std::runtime_error if `path` cannot
  // be opened.
  CandumpLogPort(hal::CanPort& inner, const std::string& path, std::string interface,
                 std::function<std::int64_t()> clock_us);
  ~CandumpLogPort() override;

  hal::SendResult send(const can::CanFrame& frame) override;  // logged if it was sent
  bool receive(hal::ReceivedFrame& out) override;
  bool wait_readable(std::int64_t timeout_us) override { return inner_.wait_readable(timeout_us); }
  hal::BusState bus_state() const override { return inner_.bus_state(); }
  bool restart() override { return inner_.restart(); }
  const hal::PortCounters& counters() const override { return inner_.counters(); }

  std::uint64_t lines() const { return lines_; }
  void flush();
  // Received frames are stamped with their receive time from the port (ReceivedFrame's kernel
  // stamp, when it has one) instead of clock_us: for wall-clock logs, one clock read less per
  // frame (a trapped system call under User-Mode Linux).
  void use_receive_stamps() { receive_stamps_ = true; }

 private:
  void log(const can::CanFrame& frame, std::int64_t timestamp_us);

  hal::CanPort& inner_;
  std::unique_ptr<std::ostream> out_;
  std::string interface_;
  std::function<std::int64_t()> clock_us_;
  std::uint64_t lines_ = 0;
  bool receive_stamps_ = false;
};

}  // namespace needle::hal
