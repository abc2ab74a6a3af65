#include "sim_host/display/display_option.hpp"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <thread>

#include "firmware/robot/joint_limits.hpp"
#include "sim_host/display/display_server.hpp"
#include "sim_host/display/pacer.hpp"
#include "sim_host/display/sample_builder.hpp"

namespace needle::display {

class DisplaySession {
 public:
  DisplaySession(const DisplayOptions& options, const runner::RunSetup& setup, double pace,
                 double linger_s)
      : server(options),
        builder(setup.path.samples, setup.path.goal_position_m, setup.insertion_start_index,
                setup.insertion_end_index),
        pacer(pace),
        linger_s_(linger_s) {}
  ~DisplaySession() {
    if (linger_s_ > 0.0) {  // keep the last frame on screen after the run (manual use)
      std::fprintf(stderr, "needle_insertion: display stays up for %.0f s\n", linger_s_);
      std::this_thread::sleep_for(std::chrono::duration<double>(linger_s_));
    }
  }
  DisplayServer server;
  SampleBuilder builder;
  Pacer pacer;
  std::uint32_t run = 0;
  double last_t_s = -1.0;

 private:
  double linger_s_;
};

void DisplaySessionDeleter::operator()(DisplaySession* session) const { delete session; }

void add_display_options(CLI::App& app, DisplayCli& cli) {
  app.add_option("--display", cli.port,
                 "serve the operator display (read-only page + server-sent events) on this TCP "
                 "port, 0 = any free port")
      ->check(CLI::Range(0, 65535));
  app.add_option("--display-address", cli.address, "address the display binds to")
      ->capture_default_str();
  app.add_option("--display-pace", cli.pace,
                 "with --display and --lockstep: simulated seconds per wall-clock second (0 = as "
                 "fast as possible)")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  app.add_option("--display-linger-s", cli.linger_s,
                 "keep serving the display this long after the runs end")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_option("--display-www", cli.www_dir,
                 "folder of the page (default: the build's sim_host/display/www)");
}

DisplayHandle start_display(const DisplayCli& cli, const runner::RunSetup& setup,
                            runner::LoopOptions& loop) {
  if (cli.port < 0) return nullptr;
  DisplayOptions options;
  options.address = cli.address;
  options.port = cli.port;
  options.www_dir = cli.www_dir.empty() ? std::string(NEEDLE_DISPLAY_WWW_DIR) : cli.www_dir;
  options.tracker_rate_hz = setup.scenario.tracker.rate_hz;
  const control::SupervisorConfig& sup = setup.controller.supervisor;
  nlohmann::json limits = nlohmann::json::array();
  for (double l : robot::lbr_med7::kPositionLimit_rad) limits.push_back(l * 180.0 / robot::kPi);
  const Eigen::Vector3d insertion =
      setup.path.samples.at(setup.insertion_end_index).tool_position_m -
      setup.path.samples.at(setup.insertion_start_index).tool_position_m;
  options.page_config = {{"innovation_threshold", sup.innovation_threshold},
                         {"tracking_stale_ms", sup.tracking_stale_cycles * 5.0},
                         {"joint_limits_deg", limits},
                         {"tracker_rate_hz", setup.scenario.tracker.rate_hz},
                         {"insertion_depth_mm", insertion.norm() * 1e3},
                         {"bus", runner::bus_name(loop.bus)},
                         {"lockstep", loop.lockstep},
                         {"pace", loop.lockstep ? cli.pace : 1.0},
                         {"gp", setup.gp_source}};
  DisplayHandle session(
      new DisplaySession(options, setup, loop.lockstep ? cli.pace : 0.0, cli.linger_s));
  std::fprintf(stderr, "needle_insertion: operator display at http://%s:%d/\n",
               options.address.c_str(), session->server.port());
  DisplaySession* s = session.get();
  loop.on_cycle = [s](const control::Telemetry& tel, const runner::CycleContext& context) {
    if (tel.t_s < s->last_t_s) ++s->run;  // the next run (reactive baseline) starts again at 0
    s->last_t_s = tel.t_s;
    DisplaySample sample = s->builder.build(tel, context.truth_t_s, context.truth, context.bus);
    sample.run = s->run;
    s->server.publish(sample);
    s->pacer.wait(tel.t_s);
  };
  return session;
}

void add_display_summary(DisplaySession& session, const std::string& out_dir,
                         nlohmann::json& summary) {
  session.server.flush();
  summary["display"] = session.server.stats();
  std::ofstream(out_dir + "/summary.json") << summary.dump(2) << '\n';
}

}  // namespace needle::display
