// lbr_sim: the LBR Med 7 simulator (rigid-body plant, seven CiA 402 drives, tracker gateway)
// on a SocketCAN interface.
//   lbr_sim --bus vcan0 --scenario sim_host/sim/scenarios/default.json --seed 3 --log-dir out/
// Lockstep (default): one period per SYNC, deterministic; realtime: node time = wall clock.
// Accepts --interface as a synonym of --bus, so it can stand in for needle_sim_nodes.
// Exits after --idle-exit-s without frames (--first-frame-wait-s before the first), after
// --max-sim-s of node time, or on SIGINT/SIGTERM.
// --log-dir also gets the truth a scorer needs (target_truth.csv, truth_meta.json:
// sim_host/runner/truth_log.hpp) and drive_events.csv: every change of a drive's CiA 402 state
// with the node time (and the wall time), whether its power stage follows the command and
// whether its holding brake is applied (heartbeat-loss tests read the reaction from it).
#include <CLI/CLI.hpp>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <exception>
#include <fstream>
#include <memory>
#include <string>

#include "hal/robot/real_time.hpp"
#include "hal/socketcan/socketcan_port.hpp"
#include "sim_host/runner/truth_log.hpp"
#include "sim_host/sim/simulator.hpp"

#ifndef NEEDLE_DEFAULT_SCENARIO
#define NEEDLE_DEFAULT_SCENARIO "sim_host/sim/scenarios/default.json"
#endif

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

// Writes a row whenever a drive's state, power stage, brake or torque changes. brake_applied is
// the drive's state machine; holding_brake and torque_off are what the drive applies to the joint
// (a fault reaction engages the holding brake before the state machine reaches Fault).
class DriveEventLog {
 public:
  explicit DriveEventLog(const std::string& path) : out_(path) {
    if (!out_) throw std::runtime_error(path + ": cannot write");
    out_ << "t_s,wall_s,joint,state,follows_command,braking,brake_applied,holding_brake,torque_"
            "off\n";
    out_.precision(9);
  }
  void poll(needle::sim::Simulator& sim) {
    double wall_s = -1.0;  // read only when a row is written (a trapped system call in UML)
    for (int j = 0; j < needle::kJoints; ++j) {
      const auto& drive = sim.host().drive(j);
      const auto& m = drive.state_machine();
      const bool holding = sim.plant().brake_engaged(j);
      const bool torque_off = drive.applied_torque_Nm() == 0.0;
      const int code = static_cast<int>(m.state()) * 16 + (m.follows_command() ? 8 : 0) +
                       (m.brake_applied() ? 4 : 0) + (holding ? 2 : 0) + (torque_off ? 1 : 0);
      if (code == last_[static_cast<std::size_t>(j)]) continue;
      last_[static_cast<std::size_t>(j)] = code;
      if (wall_s < 0.0)
        wall_s = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
                     .count();
      out_ << sim.now_s() << ',' << std::fixed << wall_s << std::defaultfloat << ',' << j + 1 << ','
           << needle::can::cia402::to_string(m.state()) << ',' << m.follows_command() << ','
           << m.braking() << ',' << m.brake_applied() << ',' << holding << ',' << torque_off
           << '\n';
    }
  }
  void flush() { out_.flush(); }

 private:
  std::ofstream out_;
  std::array<int, needle::kJoints> last_{-1, -1, -1, -1, -1, -1, -1};
};

struct SimCli {
  std::string bus = "vcan0";
  std::string scenario_path = NEEDLE_DEFAULT_SCENARIO;
  std::string clock = "lockstep";
  std::string log_dir;
  std::int64_t seed = -1;
  double idle_exit_s = 5.0;
  double first_frame_wait_s = 60.0;
  double max_sim_s = 0.0;
  int priority = 0;
};

void add_options(CLI::App& app, SimCli& cli) {
  app.add_option("--bus,--interface", cli.bus, "SocketCAN interface")->capture_default_str();
  app.add_option("--scenario", cli.scenario_path, "scenario JSON")->capture_default_str();
  app.add_option("--seed", cli.seed, "overrides the scenario's seed")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--clock", cli.clock, "lockstep | realtime")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  app.add_option("--log-dir", cli.log_dir,
                 "write bus.log (candump), joints.csv, tracker_truth.csv here");
  app.add_option("--idle-exit-s", cli.idle_exit_s,
                 "once frames have arrived, exit after this long without one")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--first-frame-wait-s", cli.first_frame_wait_s,
                 "exit if no frame arrives this long after start (a controller started on a "
                 "loaded host can take seconds to send its first)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-sim-s", cli.max_sim_s, "exit after this much node time (0: no limit)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--priority", cli.priority,
                 "realtime clock: SCHED_FIFO priority (0: normal scheduling); above the "
                 "controller's, as real "
                 "drives answer on their own hardware")
      ->check(CLI::Range(0, 99));
}

needle::sim::Scenario scenario_with_seed(const SimCli& cli) {
  needle::sim::Scenario scenario = needle::sim::load_scenario(cli.scenario_path);
  if (cli.seed >= 0) {
    // Re-derive every stream from the new seed (as parse_scenario does).
    scenario.seed = static_cast<std::uint64_t>(cli.seed);
    scenario.plant.seed = scenario.seed * 2 + 1;
    scenario.tracker.seed = scenario.seed * 2 + 2;
    scenario.breathing.seed = scenario.seed;
  }
  return scenario;
}

// The simulator's socket on `bus`, receiving only what the nodes answer to; null on failure.
std::unique_ptr<needle::hal::SocketCanPort> open_node_port(const std::string& bus,
                                                           std::string* error) {
  needle::hal::SocketCanOptions options;
  options.interface = bus;
  // NMT, SYNC, RPDO1/2 of drives 1..7, SDO requests to 1..7 and the tracker, master heartbeat.
  options.filters = {{0x000, 0x7FF}, {0x080, 0x7FF}, {0x200, 0x7F8}, {0x300, 0x7F8},
                     {0x600, 0x7F8}, {0x610, 0x7FF}, {0x77F, 0x7FF}};
  return needle::hal::SocketCanPort::open(options, error);
}

// Serves the bus until a signal, --idle-exit-s without frames (--first-frame-wait-s before the
// first one) or --max-sim-s of node time.
void serve(const SimCli& cli, needle::sim::Simulator& simulator, needle::hal::SocketCanPort& port,
           DriveEventLog* events) {
  double idle_s = 0.0;
  double idle_limit_s = cli.first_frame_wait_s;
  // Real time: the drives' heartbeat consumers (150 ms) are checked at least every 10 ms (and
  // on every frame); each wake-up costs system calls, which User-Mode Linux traps.
  const std::int64_t wait_us = cli.clock == "lockstep" ? 20000 : 10000;
  while (!g_stop && idle_s < idle_limit_s &&
         (cli.max_sim_s <= 0.0 || simulator.now_s() < cli.max_sim_s)) {
    // The nodes' answers to a batch of frames go out in one system call (sendmmsg).
    port.hold_sends();
    if (simulator.run_once(wait_us)) {
      idle_s = 0.0;
      idle_limit_s = cli.idle_exit_s;
    } else {
      idle_s += wait_us * 1e-6;
    }
    port.flush_sends();
    if (events) events->poll(simulator);
  }
}

void print_counters(needle::sim::Simulator& simulator) {
  const auto& c = simulator.host().counters();
  std::uint64_t rejected = 0, missed = 0;
  for (int j = 0; j < needle::kJoints; ++j) {
    rejected += simulator.host().drive(j).counters().rejects.total();
    missed += simulator.host().drive(j).counters().missed_commands;
  }
  std::printf(
      "lbr_sim: frames=%llu syncs=%llu unexpected=%llu rejected=%llu missed_commands=%llu "
      "tracker_samples=%u tracker_lost=%llu tracker_occluded=%llu saturated=%llu "
      "sim_time_s=%.3f\n",
      static_cast<unsigned long long>(c.frames), static_cast<unsigned long long>(c.syncs),
      static_cast<unsigned long long>(c.unexpected), static_cast<unsigned long long>(rejected),
      static_cast<unsigned long long>(missed), simulator.host().tracker().samples_sent(),
      static_cast<unsigned long long>(simulator.tracker().lost_count()),
      static_cast<unsigned long long>(simulator.tracker().occluded_count()),
      static_cast<unsigned long long>(simulator.plant().saturated_commands()), simulator.now_s());
}

}  // namespace

int main(int argc, char** argv) {
  using namespace needle;
  CLI::App app{"LBR Med 7 simulator: rigid-body arm, CiA 402 drives and tracker gateway on CAN"};
  SimCli cli;
  add_options(app, cli);
  CLI11_PARSE(app, argc, argv);

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    const sim::Scenario scenario = scenario_with_seed(cli);
    std::string error;
    auto port = open_node_port(cli.bus, &error);
    if (!port) {
      std::fprintf(stderr, "lbr_sim: %s\n", error.c_str());
      return 2;
    }
    sim::SimulatorOptions sim_options;
    sim_options.clock =
        cli.clock == "lockstep" ? sim::ClockMode::kLockstep : sim::ClockMode::kRealTime;
    sim_options.log_dir = cli.log_dir;
    sim_options.interface = cli.bus;
    sim::Simulator simulator(scenario, *port, sim_options);
    if (cli.priority > 0 && cli.clock == "realtime") {
      const std::string warnings = hal::enter_real_time_scheduling(cli.priority);
      if (!warnings.empty()) std::fprintf(stderr, "lbr_sim: %s\n", warnings.c_str());
    }
    simulator.power_on();
    std::fprintf(stderr, "lbr_sim: %s on %s, %s clock, truth %s, seed %llu\n",
                 cli.scenario_path.c_str(), cli.bus.c_str(), cli.clock.c_str(),
                 simulator.plant().parameters().name,
                 static_cast<unsigned long long>(scenario.seed));
    std::unique_ptr<DriveEventLog> events;
    if (!cli.log_dir.empty())
      events = std::make_unique<DriveEventLog>(cli.log_dir + "/drive_events.csv");
    serve(cli, simulator, *port, events.get());
    simulator.finish();
    if (events) events->flush();
    if (!cli.log_dir.empty())
      runner::write_truth_log(cli.log_dir, simulator.tracker(), simulator.now_s() + 1.0,
                              cli.scenario_path, scenario.seed);
    print_counters(simulator);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lbr_sim: %s\n", e.what());
    return 1;
  }
  return 0;
}
