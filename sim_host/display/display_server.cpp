#include "sim_host/display/display_server.hpp"

#include <httplib.h>
#include <pthread.h>
#include <sched.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "sim_host/display/display_state.hpp"
#include "sim_host/display/frame_stream.hpp"

namespace needle::display {
namespace {

using Clock = std::chrono::steady_clock;

std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f)
    throw std::runtime_error("display: cannot read " + path +
                             " (is the page built? target needle_display_page)");
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

// Headers of every response: nothing cached, nothing loaded from elsewhere (the page must work
// offline and must not be framed or scripted by another origin).
void harden(httplib::Response& res) {
  res.set_header("Cache-Control", "no-store");
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_header("X-Frame-Options", "DENY");
  res.set_header("Content-Security-Policy",
                 "default-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data:; "
                 "form-action 'none'");
}

// The display runs beside a SCHED_FIFO control loop and must never compete with it: its
// threads (and the HTTP workers they create, which inherit the policy) run at normal priority.
void run_at_normal_priority() {
  sched_param p{};
  p.sched_priority = 0;
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &p);
}

}  // namespace

bool runs_at_normal_priority() {
  int policy = -1;
  sched_param p{};
  return pthread_getschedparam(pthread_self(), &policy, &p) == 0 && policy == SCHED_OTHER;
}

DisplayServer::DisplayServer(const DisplayOptions& options)
    : options_(options),
      ring_(std::make_unique<Ring>()),
      stream_(std::make_unique<FrameStream>()),
      state_(std::make_unique<DisplayState>(options.tracker_rate_hz)),
      server_(std::make_unique<httplib::Server>()) {
  index_html_ = read_file(options_.www_dir + "/index.html");
  display_js_ = read_file(options_.www_dir + "/display.js");
  uplot_js_ = read_file(options_.www_dir + "/uPlot.iife.min.js");
  uplot_css_ = read_file(options_.www_dir + "/uPlot.min.css");
  config_event_ = "retry: 1000\nevent: config\ndata: " + options_.page_config.dump() + "\n\n";

  // One worker per event stream plus kPageWorkers for the page's files, so a full set of
  // streams never starves a page load (httplib queues connections beyond its workers). A
  // connection that sends nothing (half-open), sends junk or reads slowly holds a page worker
  // for at most the read / write timeout, an idle keep-alive for kKeepAlive_s.
  const std::size_t workers = static_cast<std::size_t>(options_.max_stream_clients) + kPageWorkers;
  server_->new_task_queue = [workers] { return new httplib::ThreadPool(workers); };
  server_->set_read_timeout(0, kReadTimeout_us);
  server_->set_write_timeout(2, 0);  // a client that stops reading is cut off after 2 s
  server_->set_keep_alive_timeout(kKeepAlive_s);
  server_->set_keep_alive_max_count(20);
  server_->set_payload_max_length(4096);  // GET only: no request body is ever needed
  set_up_routes();
  port_ = options_.port == 0
              ? server_->bind_to_any_port(options_.address)
              : (server_->bind_to_port(options_.address, options_.port) ? options_.port : -1);
  if (port_ <= 0)
    throw std::runtime_error("display: cannot listen on " + options_.address + ":" +
                             std::to_string(options_.port));
  server_thread_ = std::thread([this] {
    run_at_normal_priority();  // before the worker pool is created: the workers inherit it
    server_->listen_after_bind();
  });
  display_thread_ = std::thread([this] {
    run_at_normal_priority();
    display_loop();
  });
}

DisplayServer::~DisplayServer() {
  stop_ = true;
  if (display_thread_.joinable()) display_thread_.join();
  stream_->close();  // wakes every streaming client so its worker can finish
  server_->stop();
  if (server_thread_.joinable()) server_thread_.join();
}

void DisplayServer::set_up_routes() {
  // Read-only: every method but GET/HEAD is refused before routing; no route changes state.
  server_->set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    if (req.method == "GET" || req.method == "HEAD")
      return httplib::Server::HandlerResponse::Unhandled;
    ++requests_rejected_;
    harden(res);
    res.status = 405;
    res.set_header("Allow", "GET, HEAD");
    res.set_content("read-only display\n", "text/plain");
    return httplib::Server::HandlerResponse::Handled;
  });
  const auto file = [this](const std::string& route, const std::string& body, const char* type) {
    server_->Get(route, [&body, type](const httplib::Request&, httplib::Response& res) {
      harden(res);
      res.set_content(body, type);
    });
  };
  file("/", index_html_, "text/html; charset=utf-8");
  file("/index.html", index_html_, "text/html; charset=utf-8");
  file("/display.js", display_js_, "text/javascript; charset=utf-8");
  file("/uPlot.iife.min.js", uplot_js_, "text/javascript; charset=utf-8");
  file("/uPlot.min.css", uplot_css_, "text/css; charset=utf-8");

  server_->Get("/events", [this](const httplib::Request&, httplib::Response& res) {
    harden(res);
    if (clients_.fetch_add(1) >= options_.max_stream_clients) {
      --clients_;
      ++clients_refused_;
      res.status = 503;
      res.set_content("too many display clients\n", "text/plain");
      return;
    }
    ++clients_total_;
    for (int n = clients_.load(), m = clients_max_.load();
         n > m && !clients_max_.compare_exchange_weak(m, n);) {
    }
    struct Client {
      bool config_sent = false;
      std::uint64_t seq = 0;
      std::string frame, message;
    };
    auto client = std::make_shared<Client>();
    res.set_header("X-Accel-Buffering", "no");
    res.set_chunked_content_provider(
        "text/event-stream",
        [this, client](std::size_t, httplib::DataSink& sink) {
          if (!client->config_sent) {
            client->config_sent = true;
            return sink.write(config_event_.data(), config_event_.size());
          }
          std::uint64_t skipped = 0;
          const FrameStream::Wait got =
              stream_->next(client->seq, client->frame, skipped, std::chrono::milliseconds(500));
          client_frames_skipped_ +=
              skipped;  // live: a slow client's skips show while it is attached
          switch (got) {
            case FrameStream::Wait::kFrame:
              client->message = "data: " + client->frame + "\n\n";
              return sink.write(client->message.data(), client->message.size());
            case FrameStream::Wait::kTimeout:
              return sink.write(": idle\n\n", 8);  // also detects a client that went away
            case FrameStream::Wait::kClosed:
              sink.done();
              return true;
          }
          return false;
        },
        [this](bool) { --clients_; });  // the stream ended: finished, failed or disconnected
  });
}

void DisplayServer::display_loop() {
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / options_.frame_rate_hz));
  Clock::time_point next_frame = Clock::now();
  bool pending = false;
  DisplaySample sample;
  while (true) {
    const bool stopping = stop_.load();
    bool transition = false;
    while (ring_->pop(sample)) {
      transition = state_->add(sample) || transition;
      ++consumed_;
      pending = true;
    }
    const Clock::time_point now = Clock::now();
    // A transition goes out at once (the alarm's latency); otherwise at the frame rate.
    if (pending && (transition || now >= next_frame || stopping)) {
      stream_->publish(state_->frame(ring_->dropped()));
      pending = false;
      next_frame = now + period;
    }
    if (stopping) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

void DisplayServer::flush(double timeout_s) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(timeout_s));
  while (Clock::now() < deadline && consumed_.load() < ring_->pushed())
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::this_thread::sleep_for(
      std::chrono::milliseconds(50));  // > one frame period and the idle poll
}

nlohmann::json DisplayServer::stats() const {
  return {{"address", options_.address},
          {"port", port_},
          {"samples_published", ring_->pushed()},
          {"dropped", ring_->dropped()},
          {"samples_displayed", consumed_.load()},
          {"frames_sent", stream_->published()},
          {"frame_rate_hz", options_.frame_rate_hz},
          {"clients_total", clients_total_.load()},
          {"clients_max", clients_max_.load()},
          {"clients_refused", clients_refused_.load()},
          {"client_frames_skipped", client_frames_skipped_.load()},
          {"requests_rejected", requests_rejected_.load()}};
}

}  // namespace needle::display
