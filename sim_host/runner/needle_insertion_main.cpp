// needle_insertion: the main job. The firmware's controller drives the simulated LBR Med 7
// through a 10 cm needle insertion while the target breathes, then the same run with the
// reactive baseline (no prediction); writes summary.json, run.csv and the plots.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "hal/app/mpc_solver_option.hpp"
#include "sim_host/runner/closed_loop.hpp"
#ifdef NEEDLE_HAVE_DISPLAY
#include "sim_host/display/display_option.hpp"
#endif

namespace {

using namespace needle::runner;

// Exit codes besides 0 (both runs ended in hold) and 1 (error before or during the run).
constexpr int kExitNeverLeftStartup = 3;  // nothing measured
constexpr int kExitFaultStop = 4;  // a run ended in a fault stop: results and plots still written

struct CommandLine {
  std::string bus_name = "inproc";
  SetupOptions setup_options;
  LoopOptions loop;
  bool lockstep = false, reactive_only = false, no_baseline = false, no_plots = false,
       quiet = false;
  std::uint64_t seed = 0;
  CLI::Option* seed_option = nullptr;
  double insertion_speed = 0.01;
#ifdef NEEDLE_HAVE_DISPLAY
  needle::display::DisplayCli
      display_cli;  // --display PORT [--display-address A] [--display-pace X]
#endif
};

void add_options(CLI::App& app, CommandLine& cl) {
  cl.setup_options.scenario_file =
      std::string(NEEDLE_SOURCE_DIR) + "/sim_host/sim/scenarios/default.json";
  cl.loop.out_dir = "out";
  app.add_option("--bus", cl.bus_name,
                 "inproc: in-process CAN bus; vcan0: SocketCAN vcan0 (run inside with_vcan0.sh); "
                 "direct: no bus, plant called in-process")
      ->check(CLI::IsMember({"inproc", "vcan0", "direct"}))
      ->capture_default_str();
  app.add_option("--scenario", cl.setup_options.scenario_file,
                 "simulator scenario JSON (sim_host/sim/scenarios/default.json)")
      ->check(CLI::ExistingFile)
      ->capture_default_str();
  app.add_option("--motion-trace", cl.setup_options.motion_trace_file,
                 "target motion from a trace file (project trace format: "
                 "t_s,x_mm,y_mm,z_mm[,a_deg,b_deg,c_deg])")
      ->check(CLI::ExistingFile);
  app.add_option("--out", cl.loop.out_dir, "output folder")->capture_default_str();
  app.add_flag("--lockstep", cl.lockstep,
               "lockstep: the simulator advances one period per SYNC (deterministic); "
               "default real time (clock_nanosleep, SCHED_FIFO + mlockall where permitted)");
  app.add_option(
         "--duration-s", cl.loop.duration_s,
         "simulated duration (startup ~10 s (GP window fill), approach 9 s, insertion 11 s, hold)")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  cl.seed_option = app.add_option(
      "--seed", cl.seed, "random seed of the scenario (noise, dropouts, breathing variation)");
  app.add_flag("--reactive", cl.reactive_only,
               "run only the reactive baseline (GP replaced by the last measurement)");
  app.add_flag("--no-baseline", cl.no_baseline, "skip the reactive baseline run");
  app.add_flag("--gp-only", cl.setup_options.gp_only,
               "predict with the six GPs alone, without the autoregressions they are stacked with");
  app.add_flag("--no-plots", cl.no_plots, "do not call plot_run.py");
  app.add_option("--gp-params", cl.setup_options.gp_parameters_file,
                 "GP parameter file (codegen gp_fit); default: fit on a pre-operative recording")
      ->check(CLI::ExistingFile);
  app.add_option("--intervention", cl.setup_options.intervention_file,
                 "intervention JSON for the path planner")
      ->check(CLI::ExistingFile);
  app.add_option("--insertion-speed", cl.insertion_speed, "feed speed [m/s] (10 cm in 10 s)")
      ->check(CLI::Range(0.0005, 0.02))
      ->capture_default_str();
  app.add_option("--disturbance-observer", cl.setup_options.disturbance_observer_gain,
                 "gain (0..1) of the acceleration disturbance observer, 0 = off")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option(
         "--reference-smoothing-s", cl.setup_options.reference_smoothing_s,
         "time constant [s] over which each GP posterior update fades into the reference, 0 = off")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  needle::app::add_mpc_solver_option(app, cl.setup_options.mpc_solver);
  app.add_flag("--quiet", cl.quiet, "no progress line");
#ifdef NEEDLE_HAVE_DISPLAY
  needle::display::add_display_options(app, cl.display_cli);
#endif
}

// The parsed options into the loop's and the setup's settings.
void apply_options(CommandLine& cl) {
  cl.loop.bus = cl.bus_name == "vcan0"    ? Bus::kVcan0
                : cl.bus_name == "direct" ? Bus::kDirect
                                          : Bus::kInProcess;
  cl.loop.lockstep = cl.lockstep || cl.loop.bus == Bus::kDirect;
  cl.loop.progress = !cl.quiet;
  if (*cl.seed_option) cl.setup_options.seed = cl.seed;
  cl.setup_options.insertion_speed_m_s = cl.insertion_speed;
}

// Plans the path and fits (or reads) the GP, telling what was set up.
void set_up(const CommandLine& cl, RunSetup& setup) {
  std::fprintf(stderr, "needle_insertion: planning the path and fitting the GP ...\n");
  make_setup(cl.setup_options, setup);
  std::fprintf(
      stderr,
      "needle_insertion: path %zu samples (insertion %zu..%zu), GP %s, bus %s, %s, MPC %s\n",
      setup.path.samples.size(), setup.insertion_start_index, setup.insertion_end_index,
      setup.gp_source.c_str(), cl.bus_name.c_str(), cl.loop.lockstep ? "lockstep" : "real time",
      needle::app::mpc_solver_name(setup.controller.mpc_solver));
}

#ifdef NEEDLE_HAVE_DISPLAY
using Display = needle::display::DisplaySession;
void add_display_summary(Display* display, const std::string& out, nlohmann::json& summary) {
  if (display) needle::display::add_display_summary(*display, out, summary);
}
#else
struct Display;
void add_display_summary(Display*, const std::string&, nlohmann::json&) {}
#endif

// The summaries of the runs made; null: not run.
struct Runs {
  nlohmann::json predictive, reactive;
};

// The GP run into OUT, then the reactive baseline into OUT/reactive (--reactive: that alone,
// into OUT). The display (may be null) gets the summary of the run in OUT.
Runs run_insertions(CommandLine& cl, RunSetup& setup, Display* display) {
  LoopOptions& loop = cl.loop;
  Runs runs;
  const std::string out = loop.out_dir;
  std::filesystem::create_directories(out);
  needle::codegen::write_gp_parameters(out + "/gp_parameters.json",
                                       setup.gp);  // reuse with --gp-params
  if (!cl.reactive_only) {
    loop.label = "predictive";
    setup.controller.reactive = false;
    runs.predictive = run_closed_loop(setup, loop);
    add_display_summary(display, out, runs.predictive);
  }
  if (cl.reactive_only || !cl.no_baseline) {
    loop.label = "reactive";
    loop.out_dir = cl.reactive_only ? out : out + "/reactive";
    setup.controller.reactive = true;
    runs.reactive = run_closed_loop(setup, loop);
    if (cl.reactive_only) add_display_summary(display, out, runs.reactive);
    loop.out_dir = out;
  }
  return runs;
}

// A run that never left start-up measured nothing: its tip errors of 0 are no result.
bool a_run_never_left_startup(const Runs& runs) {
  for (const nlohmann::json* run : {&runs.predictive, &runs.reactive}) {
    if (!run->is_null() && (*run)["supervisor_final_state"].get<std::string>() == "startup") {
      std::fprintf(stderr,
                   "needle_insertion: error: the run never left start-up (drives not enabled or "
                   "GP window not "
                   "filled within --duration-s): no insertion, no tip error measured\n");
      return true;
    }
  }
  return false;
}

// kExitFaultStop when a run ended in a fault stop (each one told on stderr), 0 otherwise.
int fault_stop_exit_code(const Runs& runs) {
  int exit_code = 0;
  for (const nlohmann::json* run : {&runs.predictive, &runs.reactive}) {
    if (!run->is_null() && (*run)["supervisor_final_state"].get<std::string>() == "fault_stop") {
      std::fprintf(stderr, "needle_insertion: error: the %s run ended in a fault stop (%s)\n",
                   run == &runs.predictive ? "predictive" : "reactive",
                   (*run)["supervisor_final_reason"].get<std::string>().c_str());
      exit_code = kExitFaultStop;
    }
  }
  return exit_code;
}

void print_result(const char* label, const nlohmann::json& s) {
  std::printf(
      "%-10s tip vs reference: max %.4f mm / %.5f deg | tip vs truth: rms %.4f mm, max %.4f mm, "
      "max %.4f deg | "
      "GP 150 ms: rms %.4f mm | final %s (%s)\n",
      label, s["tip_error_vs_reference_mm"]["max"].get<double>(),
      s["tip_error_vs_reference_deg"]["max"].get<double>(),
      s["tip_error_vs_truth_mm"]["rms"].get<double>(),
      s["tip_error_vs_truth_mm"]["max"].get<double>(),
      s["tip_error_vs_truth_deg"]["max"].get<double>(),
      s["gp_prediction_error_150ms_mm"]["rms"].get<double>(),
      s["supervisor_final_state"].get<std::string>().c_str(),
      s["supervisor_final_reason"].get<std::string>().c_str());
}

// Prints each run's figures; with both runs, adds the baseline to OUT/summary.json and prints
// the ratio of their tip-vs-truth rms.
void report(Runs& runs, const std::string& out) {
  nlohmann::json& predictive = runs.predictive;
  const nlohmann::json& reactive = runs.reactive;
  if (!predictive.is_null()) print_result("predictive", predictive);
  if (!reactive.is_null()) print_result("reactive", reactive);
  if (predictive.is_null() || reactive.is_null()) return;
  const double p = predictive["tip_error_vs_truth_mm"]["rms"].get<double>();
  const double r = reactive["tip_error_vs_truth_mm"]["rms"].get<double>();
  predictive["reactive_baseline"] = {
      {"tip_error_vs_truth_mm", reactive["tip_error_vs_truth_mm"]},
      {"tip_error_vs_truth_deg", reactive["tip_error_vs_truth_deg"]},
      {"tip_error_vs_reference_mm", reactive["tip_error_vs_reference_mm"]},
      {"rms_ratio_reactive_over_predictive", p > 0 ? r / p : 0.0}};
  std::ofstream(out + "/summary.json") << predictive.dump(2) << '\n';
  std::printf("reactive / predictive tip-vs-truth rms: %.2f\n", p > 0 ? r / p : 0.0);
}

void plot(const std::string& out) {
  const std::string python = access("/usr/bin/python3", X_OK) == 0
                                 ? "/usr/bin/python3"
                                 : "python3";  // Debian python: python3-matplotlib
  const std::string cmd =
      python + " " + std::string(NEEDLE_SOURCE_DIR) + "/sim_host/runner/plot_run.py '" + out + "'";
  if (std::system(cmd.c_str()) != 0)
    std::fprintf(stderr, "needle_insertion: warning: plotting failed (%s)\n", cmd.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "needle_insertion: GP-predictive MPC needle insertion on the simulated KUKA LBR Med 7 R800.\n"
      "Runs the controller (firmware) against the simulator (sim_host) over the chosen bus, first "
      "with the GP\n"
      "prediction, then the reactive baseline (last measurement held) into OUT/reactive/, and "
      "plots both.\n"
      "Writes OUT/summary.json, OUT/run.csv, OUT/transitions.txt and PNG plots "
      "(python3-matplotlib)."};
  CommandLine cl;
  add_options(app, cl);
  CLI11_PARSE(app, argc, argv);

  try {
    apply_options(cl);
    if (!cl.loop.lockstep) {
      const std::string warnings = enter_real_time_scheduling();
      if (!warnings.empty())
        std::fprintf(stderr, "needle_insertion: warning: %s\n", warnings.c_str());
    }
    RunSetup setup;
    set_up(cl, setup);
#ifdef NEEDLE_HAVE_DISPLAY
    // Null without --display; lives until the plots are made.
    auto display = needle::display::start_display(cl.display_cli, setup, cl.loop);
    Runs runs = run_insertions(cl, setup, display.get());
#else
    Runs runs = run_insertions(cl, setup, nullptr);
#endif
    if (a_run_never_left_startup(runs)) return kExitNeverLeftStartup;
    const int exit_code = fault_stop_exit_code(runs);
    const std::string& out = cl.loop.out_dir;
    report(runs, out);
    if (!cl.no_plots && !cl.reactive_only) plot(out);
    return exit_code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "needle_insertion: error: %s\n", e.what());
    return 1;
  }
}
