// needle_sim_nodes: the seven simulated LBR drives and the tracker gateway on a CAN interface.
//   needle_sim_nodes --interface vcan0 --clock lockstep --idle-exit-s 5
// Lockstep: node time advances one period per SYNC (deterministic, fine inside User-Mode Linux).
// Exits after --idle-exit-s without any frame, or on SIGINT/SIGTERM; prints its counters.
#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <string>

#include "hal/socketcan/socketcan_port.hpp"
#include "sim_host/nodes/drive_plant.hpp"
#include "sim_host/nodes/node_host.hpp"
#include "sim_host/nodes/tracker_node.hpp"

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  using namespace needle;
  CLI::App app{"Simulated CiA 402 drives and tracker gateway of the needle bus"};
  std::string interface = "vcan0";
  std::string clock = "lockstep";
  double idle_exit_s = 5.0;
  app.add_option("--interface", interface, "CAN interface");
  app.add_option("--clock", clock, "lockstep | realtime")
      ->check(CLI::IsMember({"lockstep", "realtime"}));
  app.add_option("--idle-exit-s", idle_exit_s, "exit after this long without frames")
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  hal::SocketCanOptions options;
  options.interface = interface;
  // NMT, SYNC, RPDO1/2 of drives 1..7, SDO requests to 1..7 and the tracker, master heartbeat.
  options.filters = {{0x000, 0x7FF}, {0x080, 0x7FF}, {0x200, 0x7F8}, {0x300, 0x7F8},
                     {0x600, 0x7F8}, {0x610, 0x7FF}, {0x77F, 0x7FF}};
  std::string error;
  auto port = hal::SocketCanPort::open(options, &error);
  if (!port) {
    std::fprintf(stderr, "needle_sim_nodes: %s\n", error.c_str());
    return 2;
  }
  sim::DecoupledJointPlant plant;
  sim::SinusoidalBreathing breathing;
  sim::NodeHostConfig config;
  config.clock = clock == "lockstep" ? sim::ClockMode::kLockstep : sim::ClockMode::kRealTime;
  config.period_s = kSamplePeriod_s;  // the controller's Ts, which the drives expect too
  config.drives = sim::lbr_drive_parameters();
  sim::NodeHost host(*port, plant, breathing, config);
  host.power_on();
  std::fprintf(stderr, "needle_sim_nodes: on %s, %s clock\n", interface.c_str(), clock.c_str());

  double idle_s = 0.0;
  const std::int64_t wait_us = 20000;
  while (!g_stop && idle_s < idle_exit_s) {
    idle_s = host.run_once(wait_us) ? 0.0 : idle_s + wait_us * 1e-6;
  }
  const auto& c = host.counters();
  std::uint64_t rejected = 0, missed = 0;
  for (int j = 0; j < kJoints; ++j) {
    rejected += host.drive(j).counters().rejects.total();
    missed += host.drive(j).counters().missed_commands;
  }
  std::printf(
      "needle_sim_nodes: frames=%llu syncs=%llu unexpected=%llu rejected=%llu missed_commands=%llu "
      "tracker_samples=%u sim_time_s=%.3f\n",
      static_cast<unsigned long long>(c.frames), static_cast<unsigned long long>(c.syncs),
      static_cast<unsigned long long>(c.unexpected), static_cast<unsigned long long>(rejected),
      static_cast<unsigned long long>(missed), host.tracker().samples_sent(), host.now_s());
  return 0;
}
