// vcan_capture IFACE OUT_FILE [RCVBUF_BYTES]: a bus capture that loses nothing or says so.
//
// Writes every frame on IFACE to OUT_FILE in the candump log format (`candump -L`), until
// SIGINT or SIGTERM; then reads what is still queued and exits. candump dropped frames inside
// User-Mode Linux (one recvmsg and one select per frame, each a slow ptrace round trip there),
// so this reads in batches (recvmmsg) from a socket whose receive buffer is forced large
// (SO_RCVBUFFORCE, CAP_NET_ADMIN; else SO_RCVBUF up to net.core.rmem_max).
// Drops are counted twice: the kernel's running total delivered with each frame (SO_RXQ_OVFL)
// and the socket's drop counter read at the end (SO_MEMINFO), which also sees drops after the
// last frame. OUT_FILE is created only once the socket is bound: a caller may wait for it.
// Prints "vcan_capture: N frames, D dropped, receive buffer B bytes" on stderr.
// Exit: 0 nothing dropped; 3 frames were dropped; 1 error.
#include <linux/can.h>
#include <linux/can/raw.h>
#include <linux/sock_diag.h>
#include <net/if.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "hal/port/candump_log.hpp"

namespace {

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

constexpr int kBatch = 256;

struct Capture {
  int fd = -1;
  std::FILE* out = nullptr;
  std::string interface;
  std::uint64_t frames = 0;
  std::uint64_t not_standard =
      0;  // extended, remote or error frames (not in the project's log format)
  std::uint32_t drops_reported = 0;  // latest SO_RXQ_OVFL total
};

int fail(const char* what) {
  std::fprintf(stderr, "vcan_capture: %s: %s\n", what, std::strerror(errno));
  return 1;
}

// One line per frame; standard data frames through the project's formatter.
void write_frame(Capture& c, const can_frame& raw, std::int64_t stamp_us) {
  ++c.frames;
  if ((raw.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0) {
    ++c.not_standard;
    std::fprintf(c.out, "(unsupported frame, id 0x%08X)\n", raw.can_id);
    return;
  }
  needle::can::CanFrame f;
  f.id = raw.can_id & CAN_SFF_MASK;
  f.length = raw.len > 8 ? 8 : raw.len;
  std::memcpy(f.data.data(), raw.data, f.length);
  const std::string line = needle::hal::format_candump_line(stamp_us, c.interface, f);
  std::fwrite(line.data(), 1, line.size(), c.out);
  std::fputc('\n', c.out);
}

// Reads one batch without blocking; returns the number of frames, 0 if none, -1 on error.
int read_batch(Capture& c) {
  static std::array<can_frame, kBatch> frames;
  static std::array<
      std::array<char, CMSG_SPACE(sizeof(timeval)) + CMSG_SPACE(sizeof(std::uint32_t))>, kBatch>
      controls;
  static std::array<iovec, kBatch> iov;
  static std::array<mmsghdr, kBatch> msgs;
  for (int i = 0; i < kBatch; ++i) {
    iov[i] = {&frames[i], sizeof(can_frame)};
    msgs[i] = {};
    msgs[i].msg_hdr.msg_iov = &iov[i];
    msgs[i].msg_hdr.msg_iovlen = 1;
    msgs[i].msg_hdr.msg_control = controls[i].data();
    msgs[i].msg_hdr.msg_controllen = controls[i].size();
  }
  const int n = recvmmsg(c.fd, msgs.data(), kBatch, MSG_DONTWAIT, nullptr);
  if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR ? 0 : -1;
  for (int i = 0; i < n; ++i) {
    std::int64_t stamp_us = 0;
    for (cmsghdr* m = CMSG_FIRSTHDR(&msgs[i].msg_hdr); m != nullptr;
         m = CMSG_NXTHDR(&msgs[i].msg_hdr, m)) {
      if (m->cmsg_level != SOL_SOCKET) continue;
      if (m->cmsg_type == SCM_TIMESTAMP) {
        timeval tv;
        std::memcpy(&tv, CMSG_DATA(m), sizeof tv);
        stamp_us = static_cast<std::int64_t>(tv.tv_sec) * 1000000 + tv.tv_usec;
      } else if (m->cmsg_type == SO_RXQ_OVFL) {
        std::memcpy(&c.drops_reported, CMSG_DATA(m), sizeof c.drops_reported);
      }
    }
    if (msgs[i].msg_len == sizeof(can_frame)) write_frame(c, frames[i], stamp_us);
  }
  return n;
}

int open_socket(Capture& c, int rcvbuf_bytes) {
  c.fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (c.fd < 0) return fail("socket(PF_CAN)");
  const unsigned index = if_nametoindex(c.interface.c_str());
  if (index == 0) return fail(c.interface.c_str());
  const int one = 1;
  if (setsockopt(c.fd, SOL_SOCKET, SO_RCVBUFFORCE, &rcvbuf_bytes, sizeof rcvbuf_bytes) != 0 &&
      setsockopt(c.fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf_bytes, sizeof rcvbuf_bytes) != 0)
    return fail("SO_RCVBUF");
  if (setsockopt(c.fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) != 0) return fail("SO_RXQ_OVFL");
  if (setsockopt(c.fd, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof one) != 0)
    return fail("SO_TIMESTAMP");
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (bind(c.fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) return fail("bind");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3 || argc > 4) {
    std::fprintf(stderr, "usage: vcan_capture IFACE OUT_FILE [RCVBUF_BYTES]\n");
    return 2;
  }
  Capture c;
  c.interface = argv[1];
  const int rcvbuf_bytes = argc == 4 ? std::atoi(argv[3]) : 64 << 20;
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  if (open_socket(c, rcvbuf_bytes) != 0) return 1;
  c.out = std::fopen(argv[2], "w");  // created only now: the socket is bound
  if (c.out == nullptr) return fail(argv[2]);
  static char buffer[1 << 20];
  std::setvbuf(c.out, buffer, _IOFBF, sizeof buffer);

  while (!g_stop) {
    pollfd p{c.fd, POLLIN, 0};
    if (poll(&p, 1, 200) < 0 && errno != EINTR) return fail("poll");
    if (read_batch(c) < 0) return fail("recvmmsg");
  }
  int n = 0;
  while ((n = read_batch(c)) > 0) {
  }  // what is still queued
  if (n < 0) return fail("recvmmsg");

  std::uint32_t meminfo[SK_MEMINFO_VARS] = {};
  socklen_t len = sizeof meminfo;
  const bool have_meminfo = getsockopt(c.fd, SOL_SOCKET, SO_MEMINFO, meminfo, &len) == 0;
  const std::uint32_t drops = have_meminfo && meminfo[SK_MEMINFO_DROPS] > c.drops_reported
                                  ? meminfo[SK_MEMINFO_DROPS]
                                  : c.drops_reported;
  int rcvbuf = 0;
  socklen_t rlen = sizeof rcvbuf;
  getsockopt(c.fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, &rlen);
  if (std::fclose(c.out) != 0) return fail(argv[2]);
  std::fprintf(stderr, "vcan_capture: %llu frames, %u dropped, receive buffer %d bytes%s%s\n",
               static_cast<unsigned long long>(c.frames), drops, rcvbuf,
               have_meminfo ? "" : " (SO_MEMINFO unavailable: drops after the last frame not seen)",
               c.not_standard ? ", frames not in the standard format present" : "");
  return drops > 0 ? 3 : (c.not_standard ? 1 : 0);
}
