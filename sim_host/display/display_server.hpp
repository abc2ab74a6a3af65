#pragma once
// The operator display's server: a read-only HTTP server (cpp-httplib) that serves the page
// and a server-sent-events stream, and a display thread that drains the control loop's
// samples from a lock-free ring and turns them into frames at a fixed rate. The control loop
// only ever calls publish(): a copy into the ring, never a lock, a wait or an allocation.
#include <atomic>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "sim_host/display/display_sample.hpp"
#include "sim_host/display/spsc_ring.hpp"

namespace httplib {
class Server;
}

namespace needle::display {

class FrameStream;
class DisplayState;

struct DisplayOptions {
  std::string address = "127.0.0.1";
  int port = 0;                 // 0: any free port (see port())
  std::string www_dir;          // index.html, display.js, uPlot.iife.min.js, uPlot.min.css
  double frame_rate_hz = 25.0;  // frames per wall-clock second (also sent at once on a transition)
  double tracker_rate_hz = 60.0;
  int max_stream_clients = 16;  // viewers; further event streams are refused (503)
  nlohmann::json page_config;   // sent to every client first (thresholds, limits, plan)
};

// True when the calling thread runs under SCHED_OTHER (the display's threads always do).
bool runs_at_normal_priority();

class DisplayServer {
 public:
  static constexpr std::size_t kRingCapacity = 1024;  // 5 s of 5 ms cycles
  // Workers for the page's files beside one per viewer. A bad client (half-open, junk, slow)
  // holds one for at most the read timeout per read: 32 workers and 0.5 s serve a page within
  // about a second while ~50 such connections are open.
  static constexpr std::size_t kPageWorkers = 32;
  static constexpr int kReadTimeout_us = 500000;
  static constexpr int kKeepAlive_s = 1;
  using Ring = SpscRing<DisplaySample, kRingCapacity>;

  // Throws std::runtime_error when the page files are missing or the address cannot be bound.
  explicit DisplayServer(const DisplayOptions& options);
  ~DisplayServer();
  DisplayServer(const DisplayServer&) = delete;
  DisplayServer& operator=(const DisplayServer&) = delete;

  int port() const { return port_; }
  const std::string& address() const { return options_.address; }

  // Control thread: one sample per cycle. Drops (counted) when the display thread is behind.
  void publish(const DisplaySample& sample) noexcept { ring_->push(sample); }

  // Waits (up to timeout_s) until the display thread has emptied the ring and sent its frame.
  void flush(double timeout_s = 1.0);
  // samples_published, dropped, frames_sent, clients_total, clients_max, ...
  nlohmann::json stats() const;

 private:
  void display_loop();
  void set_up_routes();

  DisplayOptions options_;
  std::unique_ptr<Ring> ring_;
  std::unique_ptr<FrameStream> stream_;
  std::unique_ptr<DisplayState> state_;
  std::unique_ptr<httplib::Server> server_;
  std::string index_html_, display_js_, uplot_js_, uplot_css_, config_event_;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> consumed_{0};
  std::atomic<int> clients_{0}, clients_max_{0};
  std::atomic<std::uint64_t> clients_total_{0}, clients_refused_{0}, client_frames_skipped_{0};
  std::atomic<std::uint64_t> requests_rejected_{0};
  std::thread display_thread_, server_thread_;
};

}  // namespace needle::display
