// The SocketCAN backend on a real kernel vcan0 (run through hal/socketcan/with_vcan0.sh:
// natively, or inside User-Mode Linux): filters, receive time stamps, error frames with bus-off
// and restart, kernel receive-queue drops counted exactly, send errors counted, never blocking.
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <ctime>

#include "hal/socketcan/socketcan_port.hpp"

namespace needle::hal {
namespace {

constexpr const char* kInterface = "vcan0";

std::unique_ptr<SocketCanPort> open_port(SocketCanOptions options = {}) {
  options.interface = kInterface;
  std::string error;
  auto port = SocketCanPort::open(options, &error);
  EXPECT_NE(port, nullptr) << error;
  return port;
}

can::CanFrame frame(std::uint32_t id, std::uint8_t byte0 = 0) {
  can::CanFrame f;
  f.id = id;
  f.length = 2;
  f.data[0] = byte0;
  return f;
}

// A raw socket of the test itself, to inject what a CAN controller would report.
class RawSocket {
 public:
  RawSocket() {
    fd_ = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
    sockaddr_can a{};
    a.can_family = AF_CAN;
    a.can_ifindex = static_cast<int>(if_nametoindex(kInterface));
    ok_ = fd_ >= 0 && ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0;
  }
  ~RawSocket() {
    if (fd_ >= 0) ::close(fd_);
  }
  bool ok() const { return ok_; }
  bool send_raw(std::uint32_t can_id, std::initializer_list<std::uint8_t> data) {
    can_frame f{};
    f.can_id = can_id;
    f.can_dlc = static_cast<std::uint8_t>(data.size());
    std::size_t i = 0;
    for (std::uint8_t b : data) f.data[i++] = b;
    return ::write(fd_, &f, sizeof(f)) == static_cast<ssize_t>(sizeof(f));
  }

 private:
  int fd_ = -1;
  bool ok_ = false;
};

int drain(SocketCanPort& port, std::vector<can::CanFrame>* out = nullptr) {
  int count = 0;
  ReceivedFrame rx;
  while (port.wait_readable(50000)) {
    bool any = false;
    while (port.receive(rx)) {
      ++count;
      any = true;
      if (out) out->push_back(rx.frame);
    }
    if (!any) break;  // only error/foreign frames were waiting
  }
  return count;
}

TEST(HalSocketCanVcan, OpeningAMissingInterfaceSaysWhy) {
  SocketCanOptions options;
  options.interface = "nocan7";
  std::string error;
  EXPECT_EQ(SocketCanPort::open(options, &error), nullptr);
  EXPECT_NE(error.find("nocan7"), std::string::npos) << error;
}

TEST(HalSocketCanVcan, ReceiveFiltersPassOnlyTheirIdentifiers) {
  SocketCanOptions options;
  options.filters = {{0x181, 0x7FF}, {0x280, 0x7F8}};
  auto rx_port = open_port(options);
  auto tx_port = open_port();
  ASSERT_TRUE(rx_port && tx_port);
  for (std::uint32_t id : {0x181u, 0x182u, 0x283u, 0x288u, 0x181u, 0x600u}) {
    ASSERT_EQ(tx_port->send(frame(id)), SendResult::kSent);
  }
  RawSocket raw;
  ASSERT_TRUE(raw.ok());
  ASSERT_TRUE(raw.send_raw(0x181 | CAN_EFF_FLAG, {1}));  // extended frame: filtered (mask has EFF)
  std::vector<can::CanFrame> got;
  EXPECT_EQ(drain(*rx_port, &got), 3);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].id, 0x181u);
  EXPECT_EQ(got[1].id, 0x283u);
  EXPECT_EQ(got[2].id, 0x181u);
}

TEST(HalSocketCanVcan, HeldSendsGoOutAtTheFlushInOrderAndBurstsAreReadWhole) {
  auto rx_port = open_port();
  auto tx_port = open_port();
  ASSERT_TRUE(rx_port && tx_port);
  // 70 frames: more than one sendmmsg queue (32) and more than one recvmmsg batch (32).
  const int n = 70;
  tx_port->hold_sends();
  for (int i = 0; i < n; ++i)
    ASSERT_EQ(tx_port->send(
                  frame(0x180 + static_cast<std::uint32_t>(i % 7), static_cast<std::uint8_t>(i))),
              SendResult::kSent);
  // The frames beyond the first full queue went out when it filled; the rest wait for the flush.
  std::vector<can::CanFrame> got;
  const int before_flush = drain(*rx_port, &got);
  EXPECT_EQ(before_flush, 64);
  EXPECT_EQ(tx_port->counters().tx_frames, 64u);
  tx_port->flush_sends();
  EXPECT_EQ(tx_port->counters().tx_frames, static_cast<std::uint64_t>(n));
  EXPECT_EQ(drain(*rx_port, &got), n - before_flush);
  ASSERT_EQ(got.size(), static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(got[static_cast<std::size_t>(i)].id, 0x180u + static_cast<std::uint32_t>(i % 7));
    EXPECT_EQ(got[static_cast<std::size_t>(i)].data[0], static_cast<std::uint8_t>(i));
  }
  EXPECT_EQ(rx_port->counters().rx_frames, static_cast<std::uint64_t>(n));
  // After the flush, sends go straight out again.
  ASSERT_EQ(tx_port->send(frame(0x181)), SendResult::kSent);
  EXPECT_EQ(drain(*rx_port), 1);
}

TEST(HalSocketCanVcan, ForeignFramesCountedNotDelivered) {
  auto rx_port = open_port();
  RawSocket raw;
  ASSERT_TRUE(rx_port && raw.ok());
  ASSERT_TRUE(raw.send_raw(0x12345 | CAN_EFF_FLAG, {1, 2}));
  ASSERT_TRUE(raw.send_raw(0x123 | CAN_RTR_FLAG, {}));
  ASSERT_TRUE(raw.send_raw(0x124, {9}));
  std::vector<can::CanFrame> got;
  drain(*rx_port, &got);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].id, 0x124u);
  // Without filters the kernel passes everything; the port counts and drops what is not a
  // classic standard data frame.
  EXPECT_EQ(rx_port->counters().rx_foreign, 2u);
}

TEST(HalSocketCanVcan, ReceiveTimestampsAreKernelTimes) {
  auto rx_port = open_port();
  auto tx_port = open_port();
  ASSERT_TRUE(rx_port && tx_port);
  timespec before{};
  clock_gettime(CLOCK_REALTIME, &before);
  for (int i = 0; i < 50; ++i) tx_port->send(frame(0x100));
  std::int64_t last = 0;
  ReceivedFrame rx;
  int n = 0;
  while (rx_port->wait_readable(50000) && rx_port->receive(rx)) {
    EXPECT_GE(rx.timestamp_ns, last);
    last = rx.timestamp_ns;
    ++n;
  }
  EXPECT_EQ(n, 50);
  const std::int64_t before_ns =
      static_cast<std::int64_t>(before.tv_sec) * 1000000000LL + before.tv_nsec;
  EXPECT_GE(last, before_ns - 1000000);
  EXPECT_LE(last, before_ns + 5000000000LL);
  RecordProperty("timestamping",
                 rx_port->uses_timestamping() ? "SO_TIMESTAMPING" : "SO_TIMESTAMPNS");
}

TEST(HalSocketCanVcan, ErrorFramesDriveTheBusStateAndRestartRecovers) {
  auto port = open_port();
  RawSocket controller;
  ASSERT_TRUE(port && controller.ok());
  // Error passive reported by the controller.
  ASSERT_TRUE(controller.send_raw(CAN_ERR_FLAG | CAN_ERR_CRTL,
                                  {0, CAN_ERR_CRTL_TX_PASSIVE, 0, 0, 0, 0, 130, 0}));
  drain(*port);
  EXPECT_EQ(port->bus_state(), BusState::kErrorPassive);
  EXPECT_EQ(port->last_error_frame().tx_error_count, 130);
  // Bus-off: sends are refused, not attempted.
  ASSERT_TRUE(controller.send_raw(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0}));
  drain(*port);
  EXPECT_EQ(port->bus_state(), BusState::kBusOff);
  EXPECT_EQ(port->counters().bus_off_events, 1u);
  EXPECT_EQ(port->send(frame(0x100)), SendResult::kBusOff);
  EXPECT_EQ(port->counters().tx_refused_bus_off, 1u);
  EXPECT_EQ(port->counters().rx_error_frames, 2u);
  // Restart path: socket reopened, error active, traffic flows again.
  ASSERT_TRUE(port->restart());
  EXPECT_EQ(port->bus_state(), BusState::kErrorActive);
  auto peer = open_port();
  ASSERT_EQ(port->send(frame(0x101)), SendResult::kSent);
  std::vector<can::CanFrame> got;
  drain(*peer, &got);
  ASSERT_EQ(got.size(), 1u);
  // A controller that restarts itself (restart-ms) reports CAN_ERR_RESTARTED.
  ASSERT_TRUE(controller.send_raw(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0}));
  drain(*port);
  ASSERT_EQ(port->bus_state(), BusState::kBusOff);
  ASSERT_TRUE(controller.send_raw(CAN_ERR_FLAG | CAN_ERR_RESTARTED, {0, 0, 0, 0, 0, 0, 0, 0}));
  drain(*port);
  EXPECT_EQ(port->bus_state(), BusState::kErrorActive);
}

TEST(HalSocketCanVcan, KernelQueueDropsAreCountedExactly) {
  SocketCanOptions small;
  small.receive_buffer_bytes = 4096;  // a few frames' worth of skbs
  auto rx_port = open_port(small);
  auto tx_port = open_port();
  ASSERT_TRUE(rx_port && tx_port);
  const int sent_target = 3000;
  int sent = 0;
  for (int i = 0; i < sent_target; ++i) {
    if (tx_port->send(frame(0x100, static_cast<std::uint8_t>(i))) == SendResult::kSent)
      ++sent;
    else
      usleep(100);
  }
  int received = drain(*rx_port);
  // The kernel reports its running drop total with the next frame it queues: one more frame
  // into the now empty queue carries the count of everything lost before it.
  ASSERT_EQ(tx_port->send(frame(0x101)), SendResult::kSent);
  received += drain(*rx_port);
  EXPECT_GT(rx_port->counters().rx_dropped, 0u) << "the small queue must overflow";
  EXPECT_EQ(static_cast<std::uint64_t>(received) + rx_port->counters().rx_dropped,
            static_cast<std::uint64_t>(sent) + 1);
}

TEST(HalSocketCanVcan, SendNeverBlocksAndEveryFailureIsCounted) {
  SocketCanOptions small;
  small.send_buffer_bytes = 1024;
  auto port = open_port(small);
  ASSERT_TRUE(port);
  const int attempts = 20000;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < attempts; ++i) port->send(frame(0x100));
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const PortCounters& c = port->counters();
  EXPECT_EQ(c.tx_frames + c.tx_would_block + c.tx_no_buffers + c.tx_errors,
            static_cast<std::uint64_t>(attempts));
  EXPECT_LT(elapsed_s, 60.0) << "a blocked send would hang here";
  RecordProperty("would_block", std::to_string(c.tx_would_block));
  RecordProperty("no_buffers", std::to_string(c.tx_no_buffers));
}

TEST(HalSocketCanVcan, SendOnADownInterfaceIsAnErrorNotAHang) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root to take vcan0 down";
  auto port = open_port();
  ASSERT_TRUE(port);
  ASSERT_EQ(std::system("ip link set vcan0 down"), 0);
  const SendResult result = port->send(frame(0x100));
  ASSERT_EQ(std::system("ip link set vcan0 up"), 0);
  EXPECT_EQ(result, SendResult::kError);
  EXPECT_EQ(port->counters().tx_errors, 1u);
  EXPECT_FALSE(port->last_os_error().empty());
}

TEST(HalSocketCanVcan, ErrnoMapping) {
  EXPECT_EQ(classify_send_errno(EAGAIN), SendResult::kWouldBlock);
  EXPECT_EQ(classify_send_errno(ENOBUFS), SendResult::kNoBuffers);
  EXPECT_EQ(classify_send_errno(ENETDOWN), SendResult::kError);
}

}  // namespace
}  // namespace needle::hal
