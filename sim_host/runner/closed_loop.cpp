#include "sim_host/runner/closed_loop.hpp"

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <thread>

#include "firmware/control/controller.hpp"
#include "hal/app/supervisor_json.hpp"
#include "hal/port/in_process_bus.hpp"
#include "hal/robot/can_controller_io.hpp"
#include "hal/robot/control_cycle.hpp"
#include "hal/robot/real_time.hpp"
#include "hal/robot/robot_interface.hpp"
#include "sim_host/runner/direct_plant_io.hpp"
#include "sim_host/runner/run_recorder.hpp"
#include "sim_host/sim/simulator.hpp"
#ifdef NEEDLE_HAVE_SOCKETCAN
#include "hal/socketcan/socketcan_port.hpp"
#endif

namespace needle::runner {
namespace {

constexpr double kTs = kSamplePeriod_s;

using hal::monotonic_ns;
using hal::MonotonicClock;
using hal::PeriodicTimer;

void progress_line(const LoopOptions& options, const control::Telemetry& tel,
                   double err_ref_max_mm) {
  std::fprintf(
      stderr,
      "\r[%s] t = %6.2f s  %-10s  path %5zu  |tip-ref| %.4f mm (max so far %.4f)  mpc it %2d   ",
      options.label.c_str(), tel.t_s, control::mode_name(tel.mode), tel.path_index,
      tel.tip_error_vs_reference_m * 1e3, err_ref_max_mm, tel.mpc_iterations);
  std::fflush(stderr);
}

void write_transitions(const std::string& out_dir, const control::Supervisor& supervisor) {
  std::ofstream f(out_dir + "/transitions.txt");
  f << "# cycle t_s from -> to (reason)\n";
  const control::TransitionLog& log = supervisor.log();
  for (int i = 0; i < log.size(); ++i) {
    const control::Transition& t = log.at(i);
    f << t.cycle << ' ' << static_cast<double>(t.cycle) * kTs << ' ' << control::mode_name(t.from)
      << " -> " << control::mode_name(t.to) << " (" << control::reason_name(t.reason) << ")\n";
  }
}

// ---- direct: plant and tracker in this thread, no bus ---------------------------------------
nlohmann::json run_direct(RunSetup& setup, const LoopOptions& options,
                          control::Controller& controller) {
  const sim::Scenario& scenario = setup.scenario;
  robot::DynamicsParameters truth = sim::parameters_of(scenario.parameter_set);
  if (!scenario.friction) {
    truth.friction.viscous_Nm_s_rad.fill(0.0);
    truth.friction.coulomb_Nm.fill(0.0);
  }
  sim::RigidBodyPlant plant(truth, scenario.plant);
  sim::PlantState initial;
  for (int j = 0; j < kJoints; ++j)
    initial.q_rad(j) = scenario.initial_q_deg[static_cast<std::size_t>(j)] * robot::kPi / 180.0;
  plant.set_state(initial);
  sim::TargetTrackerSource tracker(sim::scenario_motion(scenario), scenario.goal, scenario.tracker);
  const SourceTruth target_truth(tracker);
  RunRecorder recorder(options.out_dir, setup.path.samples, setup.path.goal_position_m,
                       target_truth);
  if (!options.write_run_csv) recorder.disable_csv();
  DirectPlantIo io(plant, tracker, kTs, scenario.tracker.rate_hz);
  MonotonicClock clock;
  const hal::CycleHooks hooks{options.before_step, options.after_step};
  const auto cycles = static_cast<std::uint64_t>(std::llround(options.duration_s / kTs));
  double err_ref_max_mm = 0.0;
  for (std::uint64_t k = 0; k < cycles; ++k) {
    const double now_s = static_cast<double>(k) * kTs;
    const double compute_us =
        hal::run_control_cycle(io, controller, now_s, &clock, hooks).compute_us;
    const control::Telemetry& tel = controller.telemetry();
    recorder.record(tel, now_s, CycleTiming{compute_us, 0.0, false});
    if (options.on_cycle)
      options.on_cycle(tel, CycleContext{now_s, &tracker, control::BusHealth{}});
    if (recorder.insertion_started())
      err_ref_max_mm = std::max(err_ref_max_mm, tel.tip_error_vs_reference_m * 1e3);
    if (options.progress && k % 200 == 0) progress_line(options, tel, err_ref_max_mm);
  }
  if (options.progress) std::fprintf(stderr, "\n");
  write_transitions(options.out_dir, controller.supervisor());
  return recorder.summary({{"bus", bus_name(options.bus)},
                           {"lockstep", true},
                           {"frames_lost", 0},
                           {"tracker_samples_lost", tracker.lost_count()},
                           {"tracker_samples_occluded", tracker.occluded_count()},
                           {"plant_saturated_commands", plant.saturated_commands()},
                           {"transitions", app::transitions_json(controller.supervisor())}});
}

// ---- over CAN ----------------------------------------------------------------------------
// The simulator's and the master's ports: two ends of an in-process bus, or two sockets on vcan0.
struct CanPorts {
  std::unique_ptr<hal::InProcessBus> bus;
#ifdef NEEDLE_HAVE_SOCKETCAN
  std::unique_ptr<hal::SocketCanPort> sim_socket, master_socket;
#endif
  hal::CanPort* sim_port = nullptr;
  hal::CanPort* master_port = nullptr;
};

void open_can_ports(Bus bus_kind, CanPorts& ports) {
  if (bus_kind == Bus::kInProcess) {
    ports.bus = std::make_unique<hal::InProcessBus>(4096);
    ports.sim_port = &ports.bus->open_port();
    ports.master_port = &ports.bus->open_port();
    return;
  }
#ifdef NEEDLE_HAVE_SOCKETCAN
  std::string error;
  hal::SocketCanOptions so;
  so.interface = "vcan0";
  so.receive_buffer_bytes = 1 << 20;
  ports.sim_socket = hal::SocketCanPort::open(so, &error);
  if (!ports.sim_socket) throw std::runtime_error("vcan0 (simulator side): " + error);
  so.filters = hal::needle_master_filters();
  ports.master_socket = hal::SocketCanPort::open(so, &error);
  if (!ports.master_socket) throw std::runtime_error("vcan0 (master side): " + error);
  ports.sim_port = ports.sim_socket.get();
  ports.master_port = ports.master_socket.get();
#else
  throw std::runtime_error("this build has no SocketCAN");
#endif
}

// Stops and joins the simulator's thread when the run leaves its scope (also on a throw).
struct StopThread {
  std::atomic<bool>& running;
  std::thread& thread;
  ~StopThread() {
    running = false;
    if (thread.joinable()) thread.join();
  }
};

// The drives' own view of the run: state, brake and rejected commands of each simulated node.
nlohmann::json drive_nodes_json(sim::Simulator& simulator) {
  nlohmann::json drive_nodes = nlohmann::json::array();
  for (int j = 0; j < kJoints; ++j) {
    const sim::DriveNode& d = simulator.host().drive(j);
    drive_nodes.push_back({{"state", can::cia402::to_string(d.state_machine().state())},
                           {"brake_engaged", d.brake_engaged()},
                           {"unauthenticated_commands", d.unauthenticated_commands()},
                           {"conflicting", d.counters().rejects.conflicting}});
  }
  return drive_nodes;
}

// summary.json's keys of a run over CAN: the bus, the master's and the tracker's counters.
nlohmann::json can_summary_extra(const LoopOptions& options, const hal::RobotHealth& health,
                                 const nlohmann::json& drive_nodes, sim::Simulator& simulator,
                                 const control::Controller& controller) {
  return {{"bus", bus_name(options.bus)},
          {"drive_nodes", drive_nodes},
          {"foreign_commands", health.master.foreign_commands},
          {"lockstep", options.lockstep},
          {"frames_lost", hal::frames_lost(health)},
          {"missing_feedback", health.master.missing_feedback},
          {"tracker_samples_received", health.tracker.samples},
          {"tracker_assembler",
           {{"incomplete", health.tracker.incomplete},
            {"stale", health.tracker.rejects.stale},
            {"conflicting", health.tracker.rejects.conflicting},
            {"sequence_gaps", health.tracker.rejects.sequence_gaps},
            {"timestamp_not_increasing", health.tracker.timestamp_not_increasing},
            {"bad_quaternion", health.tracker.bad_quaternion}}},
          {"master_rejects",
           {{"stale", health.master.rejects.stale},
            {"conflicting", health.master.rejects.conflicting},
            {"total", health.master.rejects.total()},
            {"tracker_overflow", health.master.tracker_overflow}}},
          {"tracker_samples_sent", simulator.host().tracker().samples_sent()},
          {"tracker_outliers_sent", simulator.tracker().outlier_count()},
          {"tracker_samples_lost", simulator.tracker().lost_count()},
          {"tracker_samples_occluded", simulator.tracker().occluded_count()},
          {"transitions", app::transitions_json(controller.supervisor())}};
}

nlohmann::json run_can(RunSetup& setup, const LoopOptions& options,
                       control::Controller& controller) {
  CanPorts ports;
  open_can_ports(options.bus, ports);

  sim::SimulatorOptions sim_options;
  sim_options.clock = options.lockstep ? sim::ClockMode::kLockstep : sim::ClockMode::kRealTime;
  sim_options.interface = bus_name(options.bus);
  sim::Simulator simulator(setup.scenario, *ports.sim_port, sim_options);
  simulator.power_on();
  std::atomic<bool> running{true};
  std::thread sim_thread([&] {
    while (running.load(std::memory_order_relaxed)) simulator.run_once(2000);
  });
  StopThread stop_thread{running, sim_thread};

  hal::RobotInterfaceConfig rc;
  rc.period_s = kTs;
  rc.feedback_timeout_us = options.lockstep ? options.lockstep_feedback_timeout_us : 3000;
  hal::RobotInterface robot(*ports.master_port, rc);
  if (robot.start_up() != hal::HardwareReturn::kOk)
    throw std::runtime_error("CANopen start-up failed on " + std::string(bus_name(options.bus)));
  robot.request_enable(true);

  const SourceTruth target_truth(simulator.tracker());
  RunRecorder recorder(options.out_dir, setup.path.samples, setup.path.goal_position_m,
                       target_truth);
  if (!options.write_run_csv) recorder.disable_csv();
  hal::CanControllerIo io(robot);
  io.set_enable_requested(true);
  MonotonicClock clock;
  const hal::CycleHooks hooks{options.before_step, options.after_step};
  std::unique_ptr<PeriodicTimer> timer;
  if (!options.lockstep) timer = std::make_unique<PeriodicTimer>(kTs);
  const auto cycles = static_cast<std::uint64_t>(std::llround(options.duration_s / kTs));
  double err_ref_max_mm = 0.0;
  const std::int64_t wall_origin_ns = monotonic_ns();
  for (std::uint64_t k = 0; k < cycles; ++k) {
    double lateness_us = 0.0;
    if (timer) lateness_us = timer->wait();
    const double now_s = options.lockstep
                             ? static_cast<double>(k + 1) * kTs
                             : static_cast<double>(monotonic_ns() - wall_origin_ns) * 1e-9;
    const double compute_us =
        hal::run_control_cycle(io, controller, now_s, &clock, hooks).compute_us;
    // Node time of this SYNC (lockstep: written before its feedback, unchanged until the next
    // SYNC).
    const double sim_time_s = simulator.now_s();
    const control::BusHealth& bh = io.bus_health();
    const bool miss = timer && timer->overrun();
    if (miss) controller.report_deadline_miss();  // k in a row: hold, then stop (supervisor)
    const control::Telemetry& tel = controller.telemetry();
    recorder.record(tel, sim_time_s, CycleTiming{compute_us, lateness_us, miss});
    if (options.on_cycle) options.on_cycle(tel, CycleContext{sim_time_s, &simulator.tracker(), bh});
    if (recorder.insertion_started())
      err_ref_max_mm = std::max(err_ref_max_mm, tel.tip_error_vs_reference_m * 1e3);
    if (options.progress && k % 200 == 0) progress_line(options, tel, err_ref_max_mm);
  }
  if (options.progress) std::fprintf(stderr, "\n");
  double now_s = static_cast<double>(cycles + 1) * kTs;
  robot.shut_down(now_s);
  const hal::RobotHealth health = robot.health();
  write_transitions(options.out_dir, controller.supervisor());
  const nlohmann::json drive_nodes = drive_nodes_json(simulator);  // the drives' view at the end
  return recorder.summary(can_summary_extra(options, health, drive_nodes, simulator, controller));
}

}  // namespace

const char* bus_name(Bus bus) {
  switch (bus) {
    case Bus::kDirect:
      return "direct";
    case Bus::kInProcess:
      return "inproc";
    case Bus::kVcan0:
      return "vcan0";
  }
  return "unknown";
}

std::string enter_real_time_scheduling(int priority) {
  return hal::enter_real_time_scheduling(priority);
}

// What the predictor ended with: the stack's weights per axis (GP, "ar", "ar_xyz"), and the
// factor by which the innovation gates widened the model's sd.
nlohmann::json predictor_json(const control::Controller& controller) {
  static const char* const kAxes[] = {"x_mm", "y_mm", "z_mm", "rx_deg", "ry_deg", "rz_deg"};
  const gp::MotionPredictor& predictor = controller.predictor();
  nlohmann::json weights, innovation_scale;
  for (int i = 0; i < kGpOutputs; ++i) {
    const auto w = predictor.stack_weights().row(i);
    weights[kAxes[i]] = {{"gp", w(0)}, {"ar", w(1)}, {"ar_xyz", w(2)}};
    innovation_scale[kAxes[i]] = controller.telemetry().innovation_sd_scale(i);
  }
  return {{"autoregression", predictor.config().autoregression.enabled},
          {"autoregression_ready", predictor.autoregression_ready()},
          {"stack_weights", weights},
          {"innovation_sd_scale", innovation_scale}};
}

nlohmann::json run_closed_loop(RunSetup& setup, const LoopOptions& options) {
  std::filesystem::create_directories(options.out_dir);
  refresh_pointers(setup);
  control::ControllerConfig config = setup.controller;
  if (options.bus == Bus::kDirect) config.actuation_delay_cycles = 0;  // torque acts at once
  control::Controller& controller = control::controller_instance();
  const control::ConfigError error = controller.configure(config);
  if (error != control::ConfigError::kNone)
    throw std::runtime_error(std::string("controller configuration: ") + control::describe(error));
  nlohmann::json summary = options.bus == Bus::kDirect ? run_direct(setup, options, controller)
                                                       : run_can(setup, options, controller);
  summary["reactive"] = config.reactive;
  summary["predictor"] = predictor_json(controller);
  summary["gp_parameters"] = setup.gp_source;
  summary["controller_size_bytes"] = sizeof(control::Controller);
  summary["duration_s"] = options.duration_s;
  summary["insertion_speed_m_s"] = setup.path.report.feed_speed_m_s;
  std::ofstream(options.out_dir + "/summary.json") << summary.dump(2) << '\n';
  return summary;
}

}  // namespace needle::runner
