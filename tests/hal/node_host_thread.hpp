#pragma once
// Test helper: the simulated nodes on their own thread, on a port of an in-process bus, so the
// master's blocking calls (SDO, await_feedback) work exactly as over SocketCAN.
#include <atomic>
#include <thread>

#include "hal/port/in_process_bus.hpp"
#include "sim_host/nodes/node_host.hpp"

namespace needle::test {

class NodeHostThread {
 public:
  explicit NodeHostThread(hal::InProcessBus& bus, sim::NodeHostConfig config = default_config())
      : port_(bus.open_port()), host_(port_, plant_, breathing_, config) {}
  ~NodeHostThread() { stop(); }

  static sim::NodeHostConfig default_config() {
    sim::NodeHostConfig c;
    c.drives = sim::lbr_drive_parameters();
    return c;
  }
  void start() {
    host_.power_on();
    running_ = true;
    thread_ = std::thread([this] {
      while (running_) host_.run_once(2000);
    });
  }
  void stop() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }
  // Only while stopped (the thread owns them while running).
  sim::NodeHost& host() { return host_; }
  sim::DecoupledJointPlant& plant() { return plant_; }
  hal::CanPort& port() { return port_; }

 private:
  hal::CanPort& port_;
  sim::DecoupledJointPlant plant_;
  sim::SinusoidalBreathing breathing_;
  sim::NodeHost host_;
  std::atomic<bool> running_{false};
  std::thread thread_;
};

}  // namespace needle::test
