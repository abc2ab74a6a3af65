// The node host's real-time clock: the plant must cover the wall time. A master's SYNCs at 5 ms
// on an in-process bus for 10 s, plus idle polls in between (which move the node clock too):
// the plant time reached equals the wall time of the last SYNC, 10 +- 0.1 s. Wall-clock test
// with a generous tolerance (label host: not run under qemu or the sanitizers).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "firmware/can/cia301.hpp"
#include "hal/port/in_process_bus.hpp"
#include "sim_host/nodes/node_host.hpp"
#include "sim_host/nodes/tracker_node.hpp"

namespace needle::sim {
namespace {

// Sums the time the plant is advanced by.
class TimeSummingPlant final : public DrivePlant {
 public:
  void apply_torque(int, double) override {}
  void set_brake(int, bool) override {}
  JointMeasurement read(int) const override { return {}; }
  void advance(double dt_s) override { advanced_s += dt_s; }
  double advanced_s = 0.0;
};

TEST(NodeHostRealTime, PlantCoversTheWallTime) {
  hal::InProcessBus bus(4096);
  hal::CanPort& node_port = bus.open_port();
  hal::CanPort& master_port = bus.open_port();
  TimeSummingPlant plant;
  SinusoidalBreathing breathing;
  NodeHostConfig config;
  config.clock = ClockMode::kRealTime;
  config.drives = lbr_drive_parameters();
  const auto origin = std::chrono::steady_clock::now();  // the host's clock starts at construction
  NodeHost host(node_port, plant, breathing, config);
  host.power_on();
  std::atomic<bool> running{true};
  std::thread nodes([&] {
    while (running.load()) host.run_once(1000);  // 1 ms polls: node time moves between SYNCs
  });
  const double duration_s = 10.0;
  can::CanFrame sync;
  sync.id = can::cia301::kSyncCobId;
  auto next = origin;
  double last_sync_wall_s = 0.0;
  while (true) {
    next += std::chrono::milliseconds(5);
    std::this_thread::sleep_until(next);
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - origin).count();
    if (wall_s > duration_s) break;
    ASSERT_EQ(master_port.send(sync), hal::SendResult::kSent);
    last_sync_wall_s = wall_s;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // the last SYNC is handled
  running = false;
  nodes.join();
  EXPECT_GT(host.counters().syncs, 1000u);
  EXPECT_NEAR(plant.advanced_s, host.plant_time_s(), 1e-9);
  EXPECT_NEAR(plant.advanced_s, last_sync_wall_s, 0.1)
      << "plant time vs wall time of the last SYNC";
  EXPECT_NEAR(plant.advanced_s, duration_s, 0.1);
}

}  // namespace
}  // namespace needle::sim
