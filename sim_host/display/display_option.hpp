#pragma once
// needle_insertion's operator display options: --display PORT, --display-address ADDR,
// --display-pace X. Starting the display hooks it into the loop's on_cycle (publish the
// cycle, then pace a lockstep run); the display's counters go into summary.json.
#include <CLI/CLI.hpp>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "sim_host/runner/closed_loop.hpp"
#include "sim_host/runner/run_setup.hpp"

namespace needle::display {

struct DisplayCli {
  int port = -1;  // -1: no display; 0: any free port
  std::string address = "127.0.0.1";
  double pace = 1.0;  // lockstep: simulated seconds per wall second while displayed, 0 = unpaced
  double linger_s = 0.0;
  std::string www_dir;
};

void add_display_options(CLI::App& app, DisplayCli& cli);

class DisplaySession;
struct DisplaySessionDeleter {
  void operator()(DisplaySession* session) const;
};
using DisplayHandle = std::unique_ptr<DisplaySession, DisplaySessionDeleter>;

// Null when no --display was given. Prints the page's address on stderr. `setup` must outlive it.
DisplayHandle start_display(const DisplayCli& cli, const runner::RunSetup& setup,
                            runner::LoopOptions& loop);

// Lets the display catch up, adds summary["display"] and rewrites out_dir/summary.json.
void add_display_summary(DisplaySession& session, const std::string& out_dir,
                         nlohmann::json& summary);

}  // namespace needle::display
