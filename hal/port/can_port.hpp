#pragma once
// The CAN port the HAL speaks through: non-blocking send and receive of fixed-size frames with
// receive time stamps, error and overflow counters. Backends: SocketCAN (hal/socketcan) and the
// in-process bus (hal/port/in_process_bus.hpp) for unit tests and as the embedded default.
#include <cstdint>

#include "firmware/can/can_frame.hpp"

namespace needle::hal {

struct ReceivedFrame {
  can::CanFrame frame;
  std::int64_t timestamp_ns = 0;  // receive time (CLOCK_REALTIME of the kernel, or the bus's clock)
};

enum class SendResult : std::uint8_t {
  kSent,
  kWouldBlock,  // EAGAIN: socket buffer full, frame not sent (counted, never blocks)
  kNoBuffers,   // ENOBUFS: interface queue full, frame not sent (counted)
  kBusOff,      // the controller is bus-off: frame refused until restart()
  kError,       // any other failure (interface down, ...)
};

enum class BusState : std::uint8_t { kErrorActive, kErrorWarning, kErrorPassive, kBusOff };
const char* to_string(BusState state);

struct PortCounters {
  std::uint64_t tx_frames = 0;
  std::uint64_t rx_frames = 0;
  std::uint64_t tx_would_block = 0;  // EAGAIN
  std::uint64_t tx_no_buffers = 0;   // ENOBUFS
  std::uint64_t tx_refused_bus_off = 0;
  std::uint64_t tx_errors = 0;        // other send errors
  std::uint64_t rx_errors = 0;        // failed receive calls
  std::uint64_t rx_dropped = 0;       // frames the kernel/bus dropped for a full receive queue
  std::uint64_t rx_error_frames = 0;  // CAN error frames seen
  std::uint64_t rx_foreign = 0;       // extended, remote or FD frames (not on the needle bus)
  std::uint64_t bus_off_events = 0;
  std::uint64_t restarts = 0;
};

class CanPort {
 public:
  virtual ~CanPort() = default;
  // Never blocks.
  virtual SendResult send(const can::CanFrame& frame) = 0;
  // Takes one frame if one is waiting; never blocks.
  virtual bool receive(ReceivedFrame& out) = 0;
  // Waits up to timeout_us for a frame to be receivable (0 = poll). True if one is.
  virtual bool wait_readable(std::int64_t timeout_us) = 0;
  virtual BusState bus_state() const = 0;
  // Bus-off recovery: brings the port back to error-active (the caller then re-initialises the
  // nodes). Returns false if the port could not be restarted.
  virtual bool restart() = 0;
  virtual const PortCounters& counters() const = 0;
};

}  // namespace needle::hal
