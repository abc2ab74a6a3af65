// The operator display's server: read-only (every method but GET/HEAD refused, unknown paths
// 404), the event stream delivers the config and frames, and a client that stops reading or
// hangs up mid-stream neither stops the frames of another client nor blocks the publisher.
#include <gtest/gtest.h>

// Eigen (through the display's headers) before httplib: <resolv.h> defines _res, an Eigen name.
// clang-format off
#include "sim_host/display/display_server.hpp"
// clang-format on

#include <arpa/inet.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

namespace needle::display {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::string make_www() {
  const fs::path dir =
      fs::temp_directory_path() / ("needle_display_www_" + std::to_string(getpid()));
  fs::create_directories(dir);
  for (const char* name : {"index.html", "display.js", "uPlot.iife.min.js", "uPlot.min.css"})
    std::ofstream(dir / name) << "/* " << name << " */\n";
  return dir.string();
}

DisplayOptions options() {
  DisplayOptions o;
  o.www_dir = make_www();
  o.page_config = {{"innovation_threshold", 4.0}};
  return o;
}

// Publishes one sample per 5 ms (the control loop's rate) until stopped.
struct Publisher {
  DisplayServer& server;
  std::atomic<bool> run{true};
  std::atomic<std::uint64_t> worst_publish_ns{0};
  std::thread thread{[this] {
    DisplaySample s;
    for (std::uint64_t k = 0; run; ++k) {
      s.cycle = k;
      s.t_s = static_cast<double>(k) * 0.005;
      s.mode = k < 100 ? 0 : 1;
      const auto t0 = std::chrono::steady_clock::now();
      server.publish(s);
      const auto ns =
          static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                         std::chrono::steady_clock::now() - t0)
                                         .count());
      if (ns > worst_publish_ns) worst_publish_ns = ns;
      std::this_thread::sleep_for(5ms);
    }
  }};
  ~Publisher() {
    run = false;
    thread.join();
  }
};

TEST(DisplayServer, ServesThePageAndRefusesEverythingButGet) {
  DisplayServer server(options());
  httplib::Client client("127.0.0.1", server.port());
  auto page = client.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("index.html"), std::string::npos);
  EXPECT_EQ(page->get_header_value("Content-Security-Policy").rfind("default-src 'self'", 0), 0u);
  auto js = client.Get("/display.js");
  ASSERT_TRUE(js);
  EXPECT_EQ(js->status, 200);
  auto missing = client.Get("/../CMakeLists.txt");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
  const auto refused = [](const httplib::Result& res) { return res && res->status == 405; };
  EXPECT_TRUE(refused(client.Post("/", "x", "text/plain")));
  EXPECT_TRUE(refused(client.Put("/events", "x", "text/plain")));
  EXPECT_TRUE(refused(client.Delete("/events")));
  EXPECT_TRUE(refused(client.Patch("/", "x", "text/plain")));
  EXPECT_EQ(server.stats()["requests_rejected"].get<int>(), 4);
}

TEST(DisplayServer, StreamsFramesPastASlowAndADisconnectingClient) {
  DisplayServer server(options());
  Publisher publisher{server};

  // A client that connects and never reads.
  const int slow = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(server.port()));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(connect(slow, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  const std::string request = "GET /events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
  ASSERT_EQ(write(slow, request.data(), request.size()), static_cast<ssize_t>(request.size()));

  // A client that hangs up after a few frames.
  std::thread quitter([&] {
    httplib::Client c("127.0.0.1", server.port());
    int frames = 0;
    c.Get("/events", [&](const char* data, std::size_t n) {
      frames += static_cast<int>(std::string(data, n).find("data: {") != std::string::npos);
      return frames < 3;
    });
  });

  // The client that watches: it must see the config and a steady flow of frames.
  httplib::Client watcher("127.0.0.1", server.port());
  std::string received;
  int frames = 0;
  const auto start = std::chrono::steady_clock::now();
  watcher.Get("/events", [&](const char* data, std::size_t n) {
    const std::string chunk(data, n);
    received += chunk.substr(0, 200);
    for (std::size_t p = chunk.find("\ndata: {"); p != std::string::npos;
         p = chunk.find("\ndata: {", p + 1))
      ++frames;
    if (chunk.rfind("data: {", 0) == 0) ++frames;
    return std::chrono::steady_clock::now() - start < 3s;
  });
  quitter.join();
  EXPECT_NE(received.find("event: config"), std::string::npos);
  EXPECT_GE(frames, 40);  // 25 Hz for 3 s, with margin for a busy machine
  close(slow);

  const nlohmann::json stats = server.stats();
  EXPECT_GE(stats["clients_max"].get<int>(), 3);
  EXPECT_EQ(stats["dropped"].get<int>(), 0);
  EXPECT_LT(publisher.worst_publish_ns.load(), 5000000u);  // a copy into the ring, never a wait
}

TEST(DisplayServer, RefusesStreamsBeyondItsLimit) {
  DisplayOptions o = options();
  o.max_stream_clients = 1;
  DisplayServer server(o);
  std::atomic<bool> first_open{false};
  std::thread first([&] {
    httplib::Client c("127.0.0.1", server.port());
    const auto start = std::chrono::steady_clock::now();
    c.Get("/events", [&](const char*, std::size_t) {
      first_open = true;
      return std::chrono::steady_clock::now() - start < 1500ms;
    });
  });
  while (!first_open) std::this_thread::sleep_for(10ms);
  httplib::Client second("127.0.0.1", server.port());
  auto res = second.Get("/events");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 503);
  first.join();
}

}  // namespace
}  // namespace needle::display
