#pragma once
// SocketCAN backend of the CAN port: a raw CAN socket on one interface (can0, vcan0, ...).
//  - receive filters (CAN_RAW_FILTER) so only the needle bus's identifiers reach the process;
//  - error frames (CAN_RAW_ERR_FILTER) for bus-off, error-passive/warning and restarts;
//  - receive time stamps (SO_TIMESTAMPING software/hardware, else SO_TIMESTAMPNS);
//  - kernel receive-queue drops counted (SO_RXQ_OVFL; the kernel reports its running total
//    with the next frame it queues, so a drop shows up once traffic resumes);
//  - non-blocking send: EAGAIN and ENOBUFS are counted and reported, never waited for;
//  - bus-off restart: netlink restart of the controller (libsocketcan, real CAN), then the
//    socket is reopened so no stale frame survives; the caller re-initialises the nodes.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hal/port/can_port.hpp"

namespace needle::hal {

struct CanIdFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0x7FF;  // standard frames only: bits compared under the mask
};

struct SocketCanOptions {
  std::string interface = "vcan0";
  std::vector<CanIdFilter> filters;  // empty: every standard frame
  int receive_buffer_bytes = 0;      // SO_RCVBUF (0 = kernel default)
  int send_buffer_bytes = 0;         // SO_SNDBUF (0 = kernel default)
  bool receive_own_frames = false;   // CAN_RAW_RECV_OWN_MSGS
};

// Receive filters for everything on the needle bus that the master must see (feedback, tracker,
// EMCY, SDO responses, heartbeats) and its own identifiers (SYNC, NMT, RPDOs, SDO requests,
// its heartbeat), on which only another sender's frames can arrive.
std::vector<CanIdFilter> needle_master_filters();

// What the last error frame said (linux/can/error.h classes).
struct ErrorFrameInfo {
  std::uint32_t error_class = 0;    // CAN_ERR_* bits of the identifier
  std::uint8_t controller = 0;      // data[1]: CAN_ERR_CRTL_* bits
  std::uint8_t protocol = 0;        // data[2]: CAN_ERR_PROT_* bits
  std::uint8_t tx_error_count = 0;  // data[6]
  std::uint8_t rx_error_count = 0;  // data[7]
};

class SocketCanPort final : public CanPort {
 public:
  // Opens and binds the socket. On failure returns null and says why in *error.
  static std::unique_ptr<SocketCanPort> open(const SocketCanOptions& options, std::string* error);
  ~SocketCanPort() override;
  SocketCanPort(const SocketCanPort&) = delete;
  SocketCanPort& operator=(const SocketCanPort&) = delete;

  SendResult send(const can::CanFrame& frame) override;
  bool receive(ReceivedFrame& out) override;
  bool wait_readable(std::int64_t timeout_us) override;
  BusState bus_state() const override { return state_; }
  bool restart() override;
  const PortCounters& counters() const override { return counters_; }

  const ErrorFrameInfo& last_error_frame() const { return last_error_; }
  // True when the kernel delivers SO_TIMESTAMPING stamps (else SO_TIMESTAMPNS).
  bool uses_timestamping() const { return timestamping_; }
  int fd() const { return fd_; }
  const std::string& last_os_error() const { return last_os_error_; }

  // Batched sending: after hold_sends(), send() queues the frame (returns kSent; the kernel's
  // answer is counted at the flush) and flush_sends() hands the queue to the kernel in one
  // sendmmsg. Under User-Mode Linux every system call is trapped (~40 us each, measured): a node
  // host answering a SYNC with 14-18 frames saves most of a millisecond per cycle this way.
  void hold_sends();
  void flush_sends();

 private:
  explicit SocketCanPort(SocketCanOptions options);
  bool open_socket(std::string* error);
  void close_socket();
  void handle_error_frame(std::uint32_t can_id, const std::uint8_t* data);
  bool fill_receive_batch();
  void count_send_failure(int error_number);
  void send_queue();  // the held frames to the kernel (sendmmsg); holding continues

  SocketCanOptions options_;
  int fd_ = -1;
  bool timestamping_ = false;
  BusState state_ = BusState::kErrorActive;
  PortCounters counters_;
  std::uint32_t kernel_drops_seen_ = 0;  // SO_RXQ_OVFL is a running total per socket
  ErrorFrameInfo last_error_;
  std::string last_os_error_;
  // Frames read ahead by one recvmmsg (receive() hands them out one by one): one system call
  // for a burst instead of one per frame.
  struct ReceiveBatch;
  std::unique_ptr<ReceiveBatch> rx_;
  struct SendQueue;
  std::unique_ptr<SendQueue> tx_;
};

// The result a send() errno maps to (exposed for tests of the mapping itself).
SendResult classify_send_errno(int error_number);

}  // namespace needle::hal
