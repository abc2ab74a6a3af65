#include "hal/socketcan/socketcan_port.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <linux/errqueue.h>
#include <linux/net_tstamp.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>

#include "firmware/can/bus_layout.hpp"

#if defined(NEEDLE_HAVE_LIBSOCKETCAN)
#include <libsocketcan.h>
#endif

#ifndef SO_TIMESTAMPING_OLD
#define SO_TIMESTAMPING_OLD SO_TIMESTAMPING
#endif

namespace needle::hal {

SendResult classify_send_errno(int error_number) {
  switch (error_number) {
    case EAGAIN:
#if EWOULDBLOCK != EAGAIN
    case EWOULDBLOCK:
#endif
      return SendResult::kWouldBlock;
    case ENOBUFS:
      return SendResult::kNoBuffers;
    default:
      return SendResult::kError;
  }
}

std::vector<CanIdFilter> needle_master_filters() {
  using namespace can;
  std::vector<CanIdFilter> filters;
  // EMCY 0x081-0x087, TPDO1 0x181-0x187, TPDO2 0x281-0x287, SDO responses 0x581-0x587,
  // heartbeats 0x701-0x707: one filter per function code and the 8-node block 0..7.
  for (std::uint32_t base : {cia301::kEmcyBase, cia301::kTpdo1Base, cia301::kTpdo2Base,
                             cia301::kSdoTxBase, cia301::kHeartbeatBase}) {
    filters.push_back({base, 0x7F8});  // nodes 0..7 (0 is never sent by a node)
    filters.push_back({base + kTrackerNode, 0x7FF});
  }
  filters.push_back({cia301::kTpdo3Base + kTrackerNode, 0x7FF});
  filters.push_back({cia301::kTpdo4Base + kTrackerNode, 0x7FF});
  // The master's own identifiers too (SYNC, NMT, RPDO1/2, SDO requests, its heartbeat): the
  // socket does not return its own frames, so whatever arrives there has another sender.
  filters.push_back({cia301::kSyncCobId, 0x7FF});
  filters.push_back({cia301::kNmtCobId, 0x7FF});
  for (std::uint32_t base : {cia301::kRpdo1Base, cia301::kRpdo2Base, cia301::kSdoRxBase}) {
    filters.push_back({base, 0x7F8});
    filters.push_back({base + kTrackerNode, 0x7FF});
  }
  filters.push_back({cia301::kHeartbeatBase + kMasterNode, 0x7FF});
  return filters;
}

namespace {
constexpr int kBatchFrames = 32;
constexpr std::size_t kControlBytes = CMSG_SPACE(sizeof(scm_timestamping)) +
                                      CMSG_SPACE(sizeof(timespec)) +
                                      CMSG_SPACE(sizeof(std::uint32_t)) + 64;
}  // namespace

struct SocketCanPort::ReceiveBatch {
  std::array<can_frame, kBatchFrames> raw{};
  std::array<iovec, kBatchFrames> io{};
  alignas(cmsghdr) std::array<std::array<char, kControlBytes>, kBatchFrames> control{};
  std::array<mmsghdr, kBatchFrames> messages{};
  int count = 0;  // messages read
  int next = 0;   // next message to hand out
};

struct SocketCanPort::SendQueue {
  bool holding = false;
  std::array<can_frame, kBatchFrames> raw{};
  std::array<iovec, kBatchFrames> io{};
  std::array<mmsghdr, kBatchFrames> messages{};
  int count = 0;
};

SocketCanPort::SocketCanPort(SocketCanOptions options)
    : options_(std::move(options)),
      rx_(std::make_unique<ReceiveBatch>()),
      tx_(std::make_unique<SendQueue>()) {}

SocketCanPort::~SocketCanPort() { close_socket(); }

std::unique_ptr<SocketCanPort> SocketCanPort::open(const SocketCanOptions& options,
                                                   std::string* error) {
  std::unique_ptr<SocketCanPort> port(new SocketCanPort(options));
  if (!port->open_socket(error)) return nullptr;
  return port;
}

void SocketCanPort::close_socket() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  rx_->count = rx_->next = 0;  // no frame read before a restart survives it
  tx_->count = 0;
}

bool SocketCanPort::open_socket(std::string* error) {
  auto fail = [&](const char* what) {
    const int saved = errno;
    if (error)
      *error = std::string(what) + " on " + options_.interface + ": " + std::strerror(saved);
    close_socket();
    return false;
  };
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) return fail("socket(PF_CAN)");
  const unsigned index = if_nametoindex(options_.interface.c_str());
  if (index == 0) return fail("if_nametoindex");

  if (!options_.filters.empty()) {
    std::vector<can_filter> raw(options_.filters.size());
    for (std::size_t i = 0; i < raw.size(); ++i) {
      // CAN_EFF_FLAG and CAN_RTR_FLAG in the mask: only standard data frames pass.
      raw[i].can_id = options_.filters[i].id & CAN_SFF_MASK;
      raw[i].can_mask = (options_.filters[i].mask & CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    }
    if (setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, raw.data(),
                   static_cast<socklen_t>(raw.size() * sizeof(can_filter))) != 0) {
      return fail("CAN_RAW_FILTER");
    }
  }
  const can_err_mask_t error_mask = CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_BUSOFF |
                                    CAN_ERR_RESTARTED | CAN_ERR_PROT | CAN_ERR_ACK | CAN_ERR_TRX;
  if (setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &error_mask, sizeof(error_mask)) != 0) {
    return fail("CAN_RAW_ERR_FILTER");
  }
  const int own = options_.receive_own_frames ? 1 : 0;
  if (setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof(own)) != 0) {
    return fail("CAN_RAW_RECV_OWN_MSGS");
  }
  const int one = 1;
  if (setsockopt(fd_, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof(one)) != 0) return fail("SO_RXQ_OVFL");
  const int stamping = SOF_TIMESTAMPING_RX_SOFTWARE | SOF_TIMESTAMPING_SOFTWARE |
                       SOF_TIMESTAMPING_RX_HARDWARE | SOF_TIMESTAMPING_RAW_HARDWARE;
  timestamping_ =
      setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPING_OLD, &stamping, sizeof(stamping)) == 0;
  if (!timestamping_ && setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof(one)) != 0) {
    return fail("SO_TIMESTAMPNS");
  }
  if (options_.receive_buffer_bytes > 0 &&
      setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &options_.receive_buffer_bytes, sizeof(int)) != 0) {
    return fail("SO_RCVBUF");
  }
  if (options_.send_buffer_bytes > 0 &&
      setsockopt(fd_, SOL_SOCKET, SO_SNDBUF, &options_.send_buffer_bytes, sizeof(int)) != 0) {
    return fail("SO_SNDBUF");
  }
  sockaddr_can address{};
  address.can_family = AF_CAN;
  address.can_ifindex = static_cast<int>(index);
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0) return fail("bind");
  kernel_drops_seen_ = 0;
  return true;
}

SendResult SocketCanPort::send(const can::CanFrame& frame) {
  if (state_ == BusState::kBusOff) {
    ++counters_.tx_refused_bus_off;
    return SendResult::kBusOff;
  }
  if (fd_ < 0 || frame.id > can::kMaxStandardId || frame.length > can::kMaxDataLength) {
    ++counters_.tx_errors;
    return SendResult::kError;
  }
  can_frame raw{};
  raw.can_id = frame.id;
  raw.can_dlc = frame.length;
  std::memcpy(raw.data, frame.data.data(), frame.length);
  if (tx_->holding) {
    if (tx_->count == kBatchFrames) send_queue();
    tx_->raw[static_cast<std::size_t>(tx_->count++)] = raw;
    return SendResult::kSent;
  }
  const ssize_t written = ::send(fd_, &raw, sizeof(raw), MSG_DONTWAIT);
  if (written == static_cast<ssize_t>(sizeof(raw))) {
    ++counters_.tx_frames;
    return SendResult::kSent;
  }
  if (written >= 0) {
    ++counters_.tx_errors;
    return SendResult::kError;
  }
  const int error_number = errno;
  count_send_failure(error_number);
  return classify_send_errno(error_number);
}

void SocketCanPort::count_send_failure(int error_number) {
  last_os_error_ = std::strerror(error_number);
  switch (classify_send_errno(error_number)) {
    case SendResult::kWouldBlock:
      ++counters_.tx_would_block;
      break;
    case SendResult::kNoBuffers:
      ++counters_.tx_no_buffers;
      break;
    default:
      ++counters_.tx_errors;
      break;
  }
}

void SocketCanPort::hold_sends() { tx_->holding = true; }

void SocketCanPort::flush_sends() {
  send_queue();
  tx_->holding = false;
}

void SocketCanPort::send_queue() {
  SendQueue& q = *tx_;
  int done = 0;
  // Bounded: every pass sends at least one frame or counts one as failed.
  while (done < q.count && fd_ >= 0) {
    const int n = q.count - done;
    for (int i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      q.io[k] = iovec{&q.raw[static_cast<std::size_t>(done + i)], sizeof(can_frame)};
      q.messages[k] = mmsghdr{};
      q.messages[k].msg_hdr.msg_iov = &q.io[k];
      q.messages[k].msg_hdr.msg_iovlen = 1;
    }
    const int sent = ::sendmmsg(fd_, q.messages.data(), static_cast<unsigned>(n), MSG_DONTWAIT);
    if (sent > 0) {
      counters_.tx_frames += static_cast<std::uint64_t>(sent);
      done += sent;
    } else {
      count_send_failure(sent < 0 ? errno
                                  : EIO);  // this frame is lost, as a failed send() would be
      ++done;
    }
  }
  if (fd_ < 0) counters_.tx_errors += static_cast<std::uint64_t>(q.count - done);
  q.count = 0;
}

void SocketCanPort::handle_error_frame(std::uint32_t can_id, const std::uint8_t* data) {
  ++counters_.rx_error_frames;
  last_error_ = ErrorFrameInfo{can_id & CAN_ERR_MASK, data[1], data[2], data[6], data[7]};
  if ((can_id & CAN_ERR_BUSOFF) != 0) {
    if (state_ != BusState::kBusOff) ++counters_.bus_off_events;
    state_ = BusState::kBusOff;
    return;
  }
  if ((can_id & CAN_ERR_RESTARTED) != 0) {
    state_ = BusState::kErrorActive;
    return;
  }
  if ((can_id & CAN_ERR_CRTL) != 0 && state_ != BusState::kBusOff) {
    const std::uint8_t c = data[1];
    if ((c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0)
      state_ = BusState::kErrorPassive;
    else if ((c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0)
      state_ = BusState::kErrorWarning;
#ifdef CAN_ERR_CRTL_ACTIVE
    else if ((c & CAN_ERR_CRTL_ACTIVE) != 0)
      state_ = BusState::kErrorActive;
#endif
    if ((c & CAN_ERR_CRTL_RX_OVERFLOW) != 0) ++counters_.rx_dropped;  // controller FIFO overrun
  }
}

bool SocketCanPort::fill_receive_batch() {
  ReceiveBatch& b = *rx_;
  b.count = b.next = 0;
  for (int i = 0; i < kBatchFrames; ++i) {
    const auto k = static_cast<std::size_t>(i);
    b.io[k] = iovec{&b.raw[k], sizeof(can_frame)};
    b.messages[k] = mmsghdr{};
    b.messages[k].msg_hdr.msg_iov = &b.io[k];
    b.messages[k].msg_hdr.msg_iovlen = 1;
    b.messages[k].msg_hdr.msg_control = b.control[k].data();
    b.messages[k].msg_hdr.msg_controllen = kControlBytes;
  }
  const int got = ::recvmmsg(fd_, b.messages.data(), kBatchFrames, MSG_DONTWAIT, nullptr);
  if (got < 0) {
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      ++counters_.rx_errors;
      last_os_error_ = std::strerror(errno);
    }
    return false;
  }
  b.count = got;
  return got > 0;
}

bool SocketCanPort::receive(ReceivedFrame& out) {
  if (fd_ < 0) return false;
  // Bounded: error and foreign frames are consumed here, at most a few per call.
  for (int attempt = 0; attempt < 64; ++attempt) {
    if (rx_->next == rx_->count && !fill_receive_batch()) return false;
    const auto k = static_cast<std::size_t>(rx_->next++);
    const can_frame& raw = rx_->raw[k];
    msghdr& message = rx_->messages[k].msg_hdr;
    const auto got = static_cast<ssize_t>(rx_->messages[k].msg_len);
    std::int64_t stamp_ns = 0;
    for (cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr; c = CMSG_NXTHDR(&message, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SO_TIMESTAMPING_OLD) {
        scm_timestamping ts;
        std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
        const timespec& chosen =
            (ts.ts[2].tv_sec != 0 || ts.ts[2].tv_nsec != 0) ? ts.ts[2] : ts.ts[0];
        stamp_ns = static_cast<std::int64_t>(chosen.tv_sec) * 1000000000LL + chosen.tv_nsec;
      } else if (c->cmsg_type == SO_TIMESTAMPNS) {
        timespec ts;
        std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
        stamp_ns = static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t total = 0;
        std::memcpy(&total, CMSG_DATA(c), sizeof(total));
        counters_.rx_dropped += static_cast<std::uint32_t>(total - kernel_drops_seen_);
        kernel_drops_seen_ = total;
      }
    }
    if (got != static_cast<ssize_t>(sizeof(raw))) {  // CAN FD or truncated
      ++counters_.rx_foreign;
      continue;
    }
    if ((raw.can_id & CAN_ERR_FLAG) != 0) {
      handle_error_frame(raw.can_id, raw.data);
      continue;
    }
    if ((raw.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) != 0 || raw.can_dlc > can::kMaxDataLength) {
      ++counters_.rx_foreign;
      continue;
    }
    out.frame = can::CanFrame{};
    out.frame.id = raw.can_id & CAN_SFF_MASK;
    out.frame.length = raw.can_dlc;
    std::memcpy(out.frame.data.data(), raw.data, raw.can_dlc);
    out.timestamp_ns = stamp_ns;
    ++counters_.rx_frames;
    return true;
  }
  return false;
}

bool SocketCanPort::wait_readable(std::int64_t timeout_us) {
  if (fd_ < 0) return false;
  if (rx_->next < rx_->count) return true;  // read ahead, not yet handed out
  pollfd p{fd_, POLLIN, 0};
  const int timeout_ms = timeout_us <= 0 ? 0 : static_cast<int>((timeout_us + 999) / 1000);
  const int ready = ::poll(&p, 1, timeout_ms);
  return ready > 0 && (p.revents & POLLIN) != 0;
}

bool SocketCanPort::restart() {
  ++counters_.restarts;
#if defined(NEEDLE_HAVE_LIBSOCKETCAN)
  // Real controllers: ask the driver to leave bus-off now (fails harmlessly on vcan, which has no
  // CAN controller, or where the interface restarts itself via restart-ms).
  (void)can_do_restart(options_.interface.c_str());
#endif
  close_socket();
  std::string error;
  if (!open_socket(&error)) {
    last_os_error_ = error;
    return false;
  }
  state_ = BusState::kErrorActive;
  return true;
}

}  // namespace needle::hal
