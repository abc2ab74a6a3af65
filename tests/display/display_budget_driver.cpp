// Instruction-count driver of the operator display: the direct closed loop of the controller-step
// budget (tests/integration/closed_loop_budget_driver.cpp), every step() one callgrind region, with
// the operator display off, or on with a client attached to its event stream. The display runs on
// other threads; run_display_instructions.sh compares the control thread's worst step.
// usage: display_budget_driver off|on DURATION_S GP_PARAMETER_FILE
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <memory>
#include <thread>

// The project's headers (Eigen) before httplib: <resolv.h> defines _res, an Eigen name.
// clang-format off
#include "sim_host/display/display_server.hpp"
#include "sim_host/display/sample_builder.hpp"
#include "sim_host/runner/closed_loop.hpp"
#include "tests/timing/instruction_budget.hpp"
// clang-format on

#include <httplib.h>

int main(int argc, char** argv) {
  using namespace needle;
  if (argc != 4 || (std::strcmp(argv[1], "on") != 0 && std::strcmp(argv[1], "off") != 0)) {
    std::fprintf(stderr, "usage: display_budget_driver off|on DURATION_S GP_PARAMETER_FILE\n");
    return 2;
  }
  const bool display_on = std::strcmp(argv[1], "on") == 0;
  try {
    runner::SetupOptions o;
    o.scenario_file = std::string(NEEDLE_SOURCE_DIR) + "/sim_host/sim/scenarios/default.json";
    o.approach_duration_s = 4.0;
    o.dwell_at_entry_s = 0.5;
    o.insertion_speed_m_s = 0.02;
    o.gp_parameters_file = argv[3];
    runner::RunSetup setup;
    runner::make_setup(o, setup);
    runner::LoopOptions loop;
    loop.bus = runner::Bus::kDirect;
    loop.duration_s = std::atof(argv[2]);
    loop.out_dir =
        (std::filesystem::temp_directory_path() / ("needle_display_budget_" + std::string(argv[1])))
            .string();
    loop.progress = false;
    loop.before_step = [] { timing::begin_region(); };
    loop.after_step = [] { timing::end_region(); };

    std::unique_ptr<display::DisplayServer> server;
    std::unique_ptr<display::SampleBuilder> builder;
    std::thread client;
    if (display_on) {
      display::DisplayOptions d;
      d.www_dir = NEEDLE_DISPLAY_WWW_DIR;
      server = std::make_unique<display::DisplayServer>(d);
      builder = std::make_unique<display::SampleBuilder>(
          setup.path.samples, setup.path.goal_position_m, setup.insertion_start_index,
          setup.insertion_end_index);
      const int port = server->port();
      client = std::thread([port] {
        httplib::Client c("127.0.0.1", port);
        c.set_read_timeout(30, 0);
        c.Get("/events", [](const char*, std::size_t) { return true; });  // until the server closes
      });
      while (server->stats()["clients_max"].get<int>() < 1)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      loop.on_cycle = [&](const control::Telemetry& tel, const runner::CycleContext& c) {
        server->publish(builder->build(tel, c.truth_t_s, c.truth, c.bus));
      };
    }
    const nlohmann::json s = runner::run_closed_loop(setup, loop);
    if (server) {
      server->flush();
      std::printf("display %s\n", server->stats().dump().c_str());
      server.reset();  // closes the stream: the client returns
      client.join();
    }
    std::printf("cycles %llu, final %s\n",
                static_cast<unsigned long long>(s["cycles"].get<std::uint64_t>()),
                s["supervisor_final_state"].get<std::string>().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "display_budget_driver: %s\n", e.what());
    return 1;
  }
  return 0;
}
