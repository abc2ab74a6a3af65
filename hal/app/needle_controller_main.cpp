// needle_controller: the product. The firmware's controller on a SocketCAN bus with seven CiA 402
// drives and the tracker gateway (a robot on can0, or lbr_sim on vcan0):
//   needle_controller --interface can0 --gp-params gp.json --path path.json --target-abc-deg 0 8
//   180 --log-dir run/ needle_controller record --interface can0 --path path.json --target-abc-deg
//   0 8 180 --duration-s 70 --out trace.csv
// SIGINT / SIGTERM: controlled stop (drives disabled, holding brakes on). Exit codes: see
// hal/app/controller_session.hpp.
#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "codegen/path/path_file.hpp"
#include "hal/app/controller_session.hpp"
#include "hal/app/mpc_solver_option.hpp"
#include "hal/app/product_setup.hpp"

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

void add_bus_options(CLI::App& app, needle::app::SessionOptions& s) {
  app.add_option("--interface", s.interface,
                 "SocketCAN interface (can0 on the robot, vcan0 against lbr_sim)")
      ->capture_default_str();
  app.add_flag("--lockstep", s.lockstep,
               "no real-time pacing: each cycle waits for the nodes (lbr_sim --clock lockstep)");
  app.add_option("--boot-timeout-s", s.boot_timeout_s, "NMT: every node's boot-up within this")
      ->check(CLI::Range(0.1, 60.0))
      ->capture_default_str();
  app.add_option("--cpu", s.cpu, "pin the control thread to this CPU")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--priority", s.priority, "SCHED_FIFO priority")
      ->check(CLI::Range(1, 99))
      ->capture_default_str();
  app.add_option("--feedback-timeout-us", s.feedback_timeout_us,
                 "real time: wait this long for the drives' feedback of a SYNC")
      ->check(CLI::Range(500, 4500))
      ->capture_default_str();
  app.add_flag(
      "--quiet", [&s](std::int64_t) { s.progress = false; }, "no progress line");
}

// The insertion's files and options (the command without a subcommand).
void add_insertion_options(CLI::App& app, needle::app::SessionOptions& session,
                           needle::app::ProductFiles& files, std::vector<double>& abc) {
  app.add_option("--gp-params", files.gp_parameters_file, "GP parameter file (gp_fit)")
      ->check(CLI::ExistingFile);
  app.add_option("--path", files.path_file, "planned path file (plan_path)")
      ->check(CLI::ExistingFile);
  app.add_option("--target-abc-deg", abc,
                 "registered target orientation, KUKA A B C [deg] (3 values)")
      ->expected(3);
  app.add_option("--tracker-latency-s", files.tracker_latency_s, "tracker measurement latency")
      ->capture_default_str();
  app.add_flag("--reactive", files.reactive,
               "baseline: the last measurement instead of the GP prediction");
  needle::app::add_mpc_solver_option(app, files.mpc_solver);
  app.add_option("--duration-s", session.duration_s, "run for this long")
      ->check(CLI::Range(0.1, 7200.0))
      ->capture_default_str();
  app.add_option("--log-dir", session.log_dir, "cycles.csv, bus.log (candump), summary.json");
  app.add_option("--enable-timeout-s", session.enable_timeout_s,
                 "drives in Operation enabled within this")
      ->check(CLI::Range(0.05, 60.0))
      ->capture_default_str();
  app.add_option("--tracker-timeout-s", session.tracker_timeout_s,
                 "a valid tracker sample within this")
      ->check(CLI::Range(0.05, 60.0))
      ->capture_default_str();
  app.add_flag("--acknowledge-faults", session.acknowledge_faults,
               "reset drive faults at start-up (the operator checked the cause)");
}

// The `record` subcommand's options, as parsed.
struct RecordCommand {
  needle::app::SessionOptions session;
  needle::app::RecordOptions record;
  std::string path_file;
  std::vector<double> target_abc_deg;
};

CLI::App* add_record_command(CLI::App& app, RecordCommand& c) {
  CLI::App* record =
      app.add_subcommand("record", "record the tracker before the intervention (trace for gp_fit)");
  c.session.duration_s = 70.0;
  add_bus_options(*record, c.session);
  record->add_option("--duration-s", c.session.duration_s, "record for this long")
      ->check(CLI::Range(1.0, 3600.0))
      ->capture_default_str();
  record
      ->add_option("--out", c.record.trace_file,
                   "trace file to write (t_s,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg)")
      ->required();
  record
      ->add_option("--path", c.path_file,
                   "planned path file (its goal is the registered target position)")
      ->check(CLI::ExistingFile)
      ->required();
  record
      ->add_option("--target-abc-deg", c.target_abc_deg,
                   "registered target orientation, KUKA A B C [deg]")
      ->expected(3)
      ->required();
  record->add_option("--log-dir", c.session.log_dir,
                     "bus.log, summary.json (default: beside --out)");
  return record;
}

// `record`: the registered target's position is the path's goal.
int run_record_command(RecordCommand& c) {
  using namespace needle::app;
  ProductSetup path_only;
  needle::path::PlannerMargins margins;
  std::string error;
  if (!needle::path::read_path_file(c.path_file, path_only.path, margins, error)) {
    std::fprintf(stderr, "needle_controller record: path file %s refused: %s\n",
                 c.path_file.c_str(), error.c_str());
    return kExitUsage;
  }
  c.record.target_position_m = path_only.path.goal_position_m;
  c.record.target_abc_deg =
      Eigen::Vector3d(c.target_abc_deg[0], c.target_abc_deg[1], c.target_abc_deg[2]);
  if (c.session.log_dir.empty()) c.session.log_dir = c.record.trace_file + ".log";
  return record_tracker(c.session, c.record, g_stop);
}

int run_insertion_command(needle::app::ProductFiles& files, const std::vector<double>& abc,
                          const needle::app::SessionOptions& session) {
  using namespace needle::app;
  if (files.gp_parameters_file.empty() || files.path_file.empty() || abc.size() != 3 ||
      session.log_dir.empty()) {
    std::fprintf(stderr,
                 "needle_controller: --gp-params, --path, --target-abc-deg and --log-dir are "
                 "required (--help)\n");
    return kExitUsage;
  }
  files.target_abc_deg = Eigen::Vector3d(abc[0], abc[1], abc[2]);
  auto setup = std::make_unique<ProductSetup>();
  load_product_setup(files, *setup);
  return run_insertion(*setup, session, g_stop);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace needle::app;
  CLI::App app{
      "needle_controller: GP-predictive MPC needle insertion on CiA 402 drives over SocketCAN.\n"
      "Without a subcommand: runs the insertion. `record`: records the tracker (drives stay "
      "braked)."};
  SessionOptions session;
  ProductFiles files;
  std::vector<double> abc;
  session.duration_s = 40.0;
  add_bus_options(app, session);
  add_insertion_options(app, session, files, abc);
  RecordCommand record_command;
  CLI::App* record = add_record_command(app, record_command);
  CLI11_PARSE(app, argc, argv);

  install_signal_handlers();
  try {
    if (*record) return run_record_command(record_command);
    return run_insertion_command(files, abc, session);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "needle_controller: %s\n", e.what());
    return kExitUsage;
  }
}
