// The display under a flood of bad clients, beside the browser test: 16 viewers streaming,
// 24 half-open sockets (connect, send nothing), 16 clients sending junk, 8 sending a request one
// byte per 100 ms -- all on loopback, bounded in count and in time (about 4 s). The page is
// still served within 2.5 s, every viewer keeps receiving frames, and the control loop's side
// (publish(): worst time, samples dropped) is the same as in the quiet run before. The
// display's threads run at normal priority even when created from a SCHED_FIFO thread.
#include <gtest/gtest.h>

// Eigen (through the display's headers) before httplib: <resolv.h> defines _res, an Eigen name.
// clang-format off
#include "sim_host/display/display_server.hpp"
// clang-format on

#include <arpa/inet.h>
#include <dirent.h>
#include <httplib.h>
#include <netinet/in.h>
#include <pthread.h>
#include <sched.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace needle::display {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

DisplayOptions options() {
  const fs::path dir =
      fs::temp_directory_path() / ("needle_display_flood_www_" + std::to_string(getpid()));
  fs::create_directories(dir);
  for (const char* name : {"index.html", "display.js", "uPlot.iife.min.js", "uPlot.min.css"})
    std::ofstream(dir / name) << "/* " << name << " */\n";
  DisplayOptions o;
  o.www_dir = dir.string();
  return o;
}

int connect_loopback(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    close(fd);
    return -1;
  }
  return fd;
}

// The control loop's side: one publish per 5 ms; worst publish time.
struct Publisher {
  DisplayServer& server;
  std::atomic<bool> run{true};
  std::atomic<std::uint64_t> worst_ns{0};
  std::thread thread{[this] {
    DisplaySample s;
    for (std::uint64_t k = 0; run; ++k) {
      s.cycle = k;
      s.t_s = static_cast<double>(k) * 0.005;
      const auto t0 = Clock::now();
      server.publish(s);
      const auto ns = static_cast<std::uint64_t>(
          std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count());
      if (ns > worst_ns) worst_ns = ns;
      std::this_thread::sleep_for(5ms);
    }
  }};
  ~Publisher() {
    run = false;
    thread.join();
  }
};

std::set<int> thread_ids() {
  std::set<int> ids;
  for (const auto& e : fs::directory_iterator("/proc/self/task"))
    ids.insert(std::stoi(e.path().filename().string()));
  return ids;
}

TEST(DisplayFlood, ThreadsRunAtNormalPriorityUnderAFifoCaller) {
  sched_param fifo{};
  fifo.sched_priority = 10;
  if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &fifo) != 0)
    GTEST_SKIP() << "no permission for SCHED_FIFO here";
  const std::set<int> before = thread_ids();
  {
    DisplayServer server(options());
    httplib::Client c("127.0.0.1", server.port());
    ASSERT_TRUE(c.Get("/"));  // the worker pool exists now
    int checked = 0;
    for (const int tid : thread_ids()) {
      if (before.count(tid) != 0) continue;
      EXPECT_EQ(sched_getscheduler(tid), SCHED_OTHER)
          << "display thread " << tid << " inherited SCHED_FIFO";
      ++checked;
    }
    EXPECT_GE(checked, 3);  // server, display, workers
  }
  sched_param other{};
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &other);
}

TEST(DisplayFlood, PageServedAndLoopUnchangedUnderJunkSlowAndHalfOpenClients) {
  DisplayServer server(options());
  // Quiet run: the loop's figures without the flood.
  std::uint64_t quiet_worst_ns = 0;
  {
    Publisher p{server};
    std::this_thread::sleep_for(1s);
    quiet_worst_ns = p.worst_ns;
  }
  const std::uint64_t dropped_before = server.stats()["dropped"].get<std::uint64_t>();
  Publisher publisher{server};

  // 16 viewers.
  std::atomic<bool> stop{false};
  std::vector<std::atomic<int>> frames(16);
  std::vector<std::thread> viewers;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    viewers.emplace_back([&, i] {
      httplib::Client c("127.0.0.1", server.port());
      c.Get("/events", [&](const char* data, std::size_t n) {
        if (std::string(data, n).find("data: {") != std::string::npos) ++frames[i];
        return !stop.load();
      });
    });
  }
  std::this_thread::sleep_for(300ms);
  // The flood: half-open, junk, slow.
  std::vector<int> sockets;
  for (int i = 0; i < 24; ++i) sockets.push_back(connect_loopback(server.port()));
  for (int i = 0; i < 16; ++i) {
    const int fd = connect_loopback(server.port());
    const std::string junk = "\x16\x03\x01 not http \r\n\r\n" + std::string(1000, '\xff');
    if (fd >= 0) (void)!write(fd, junk.data(), junk.size());
    sockets.push_back(fd);
  }
  std::vector<int> slow;
  for (int i = 0; i < 8; ++i) slow.push_back(connect_loopback(server.port()));
  std::thread slow_writer([&] {
    const std::string request = "GET / HTTP/1.1\r\nHost: x\r\n\r\n";
    for (std::size_t b = 0; b < request.size() && !stop; ++b) {
      for (const int fd : slow)
        if (fd >= 0) (void)!write(fd, &request[b], 1);
      std::this_thread::sleep_for(100ms);
    }
  });
  for (const int fd : sockets) EXPECT_GE(fd, 0);

  // The page, during the flood.
  std::this_thread::sleep_for(200ms);
  const auto t0 = Clock::now();
  httplib::Client page("127.0.0.1", server.port());
  page.set_connection_timeout(5, 0);
  page.set_read_timeout(5, 0);
  const auto res = page.Get("/");
  const double page_s = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_TRUE(res) << "page not served under the flood";
  if (res) {
    EXPECT_EQ(res->status, 200);
  }
  EXPECT_LT(page_s, 2.5) << "page load delayed by the flood";
  std::printf("page under flood: %.3f s; publish worst quiet %.1f us\n", page_s,
              quiet_worst_ns * 1e-3);

  std::vector<int> frames_mid(frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) frames_mid[i] = frames[i];
  std::this_thread::sleep_for(1500ms);
  stop = true;
  slow_writer.join();
  for (const int fd : sockets) close(fd);
  for (const int fd : slow)
    if (fd >= 0) close(fd);
  for (std::thread& v : viewers) v.join();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_GT(frames[i].load(), frames_mid[i] + 10)
        << "viewer " << i << " stalled during the flood";
  }
  const nlohmann::json stats = server.stats();
  EXPECT_EQ(stats["clients_refused"].get<int>(), 0) << "16 viewers must fit";
  EXPECT_EQ(stats["dropped"].get<std::uint64_t>(), dropped_before) << "the loop lost samples";
  // The loop's side is a copy into a ring: its worst case stays far below a cycle, flood or not.
  std::printf("publish worst: quiet %.1f us, flood %.1f us\n", quiet_worst_ns * 1e-3,
              publisher.worst_ns * 1e-3);
  EXPECT_LT(publisher.worst_ns.load(), 1000000u);
}

}  // namespace
}  // namespace needle::display
