#include "hal/app/controller_session.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "codegen/trace/trace.hpp"
#include "firmware/control/controller.hpp"
#include "firmware/gp/pose_coordinates.hpp"
#include "hal/app/supervisor_json.hpp"
#include "hal/app/telemetry_log.hpp"
#include "hal/port/candump_log.hpp"
#include "hal/robot/can_controller_io.hpp"
#include "hal/robot/real_time.hpp"
#include "hal/socketcan/socketcan_port.hpp"

namespace needle::app {
namespace {

constexpr double kTs = kSamplePeriod_s;

// The controller's bus: the SocketCAN port, and above it the candump log of every frame.
// Stamps: cycle time in lockstep (reproducible logs), the wall clock in real time.
struct LoggedBus {
  std::unique_ptr<hal::SocketCanPort> socket;
  std::unique_ptr<hal::CandumpLogPort> log;
  double cycle_time_s = 0.0;
};

bool open_bus(const SessionOptions& o, LoggedBus& bus) {
  hal::SocketCanOptions so;
  so.interface = o.interface;
  so.filters = hal::needle_master_filters();
  so.receive_buffer_bytes =
      1 << 22;  // a loaded host must not overflow the queue (counted if it does)
  std::string error;
  bus.socket = hal::SocketCanPort::open(so, &error);
  if (!bus.socket) {
    std::fprintf(stderr, "needle_controller: cannot open %s: %s\n", o.interface.c_str(),
                 error.c_str());
    return false;
  }
  const bool lockstep = o.lockstep;
  bus.log = std::make_unique<hal::CandumpLogPort>(
      *bus.socket, o.log_dir + "/bus.log", o.interface, [&bus, lockstep] {
        if (lockstep) return static_cast<std::int64_t>(std::llround(bus.cycle_time_s * 1e6));
        return static_cast<std::int64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                             std::chrono::system_clock::now().time_since_epoch())
                                             .count());
      });
  if (!lockstep) bus.log->use_receive_stamps();
  return true;
}

hal::RobotInterfaceConfig robot_config(const SessionOptions& o) {
  hal::RobotInterfaceConfig rc;
  rc.period_s = kTs;
  rc.boot_timeout_s = o.boot_timeout_s;
  // Lockstep: waiting for the simulator is what keeps the lockstep; real time: within the cycle.
  rc.feedback_timeout_us = o.lockstep ? 500000 : o.feedback_timeout_us;
  return rc;
}

// Cycle time: k * Ts in lockstep; the monotonic clock since start in real time (absolute
// deadlines, clock_nanosleep).
class CycleClock {
 public:
  // start_s: cycle time already used (the master's clock must never go back).
  explicit CycleClock(bool lockstep, double start_s = 0.0)
      : lockstep_(lockstep), start_s_(start_s) {
    if (!lockstep) timer_ = std::make_unique<hal::PeriodicTimer>(kTs);
    origin_ns_ = hal::monotonic_ns();
  }
  // Waits for cycle k's deadline; returns its time. lateness_us: the wake-up's.
  double next(std::uint64_t k, double& lateness_us) {
    lateness_us = timer_ ? timer_->wait() : 0.0;
    return start_s_ + (lockstep_ ? static_cast<double>(k + 1) * kTs
                                 : static_cast<double>(hal::monotonic_ns() - origin_ns_) * 1e-9);
  }
  bool overrun() const { return timer_ && timer_->overrun(); }

 private:
  bool lockstep_;
  double start_s_;
  std::unique_ptr<hal::PeriodicTimer> timer_;
  std::int64_t origin_ns_ = 0;
};

nlohmann::json health_json(const hal::RobotHealth& h, const hal::PortCounters& port) {
  return {{"frames_lost", hal::frames_lost(h)},
          {"missing_feedback", h.master.missing_feedback},
          {"tracker_samples_received", h.tracker.samples},
          {"tracker_incomplete", h.tracker.incomplete},
          {"master_rejects", h.master.rejects.total()},
          {"rogue_sender_frames", h.master.rejects.conflicting + h.tracker.rejects.conflicting},
          {"tracker_overflow", h.master.tracker_overflow},
          {"rx_frames", port.rx_frames},
          {"tx_frames", port.tx_frames},
          {"rx_dropped", port.rx_dropped},
          {"tx_failures", port.tx_would_block + port.tx_no_buffers + port.tx_errors}};
}

void progress_line(const control::Telemetry& tel) {
  std::fprintf(stderr, "\r[needle_controller] t = %6.2f s  %-10s  path %5zu  |tip-ref| %.4f mm  ",
               tel.t_s, control::mode_name(tel.mode), tel.path_index,
               tel.tip_error_vs_reference_m * 1e3);
  std::fflush(stderr);
}

// Start-up watchdog: every drive in Operation enabled, and a valid tracker sample, in time.
struct StartUpWatch {
  bool drives_enabled = false, tracker_seen = false;
  std::string failure;
  double start_s = 0.0;
  bool check(const SessionOptions& o, double now_s, const hal::RobotHealth& h,
             const control::Telemetry& tel) {
    drives_enabled = drives_enabled || h.drives_enabled;
    tracker_seen = tracker_seen || tel.tracker_accounting.used > 0;
    if (!drives_enabled && now_s > start_s + o.enable_timeout_s) {
      failure = "the drives did not reach Operation enabled within " +
                std::to_string(o.enable_timeout_s) + " s (states:";
      for (auto s : h.drive_state) failure += std::string(" ") + can::cia402::to_string(s);
      failure += "; a drive in Fault needs --acknowledge-faults)";
    } else if (!tracker_seen && now_s > start_s + o.tracker_timeout_s) {
      failure = "no valid tracker sample within " + std::to_string(o.tracker_timeout_s) + " s";
    }
    return failure.empty();
  }
};

// The operator's fault acknowledgement: a drive still in its fault reaction (braking) cannot be
// reset yet, so first run zero-command cycles until none is (at most 1 s), then send the reset.
double acknowledge_drive_faults(hal::RobotInterface& robot, bool lockstep) {
  double now_s = 0.0;
  hal::JointState state;
  CycleClock clock(lockstep);
  for (std::uint64_t k = 0; k < 200; ++k) {
    double lateness_us = 0.0;
    now_s = clock.next(k, lateness_us);
    robot.read(now_s, state);
    robot.write(hal::JointCommand{});
    bool reacting = false;
    for (auto d : state.drive_state)
      reacting = reacting || d == can::cia402::DriveState::kFaultReactionActive;
    if (!reacting) break;
  }
  robot.acknowledge_faults();
  return now_s;
}

void write_summary(const SessionOptions& o, nlohmann::json s) {
  s["interface"] = o.interface;
  s["lockstep"] = o.lockstep;
  std::ofstream(o.log_dir + "/summary.json") << s.dump(2) << '\n';
}

// Real-time scheduling (unless lockstep), then the controller's configuration; false: refused.
bool configure_controller(const ProductSetup& setup, const SessionOptions& o,
                          control::Controller& controller) {
  if (!o.lockstep) {
    const std::string warnings = hal::enter_real_time_scheduling(o.priority, o.cpu);
    if (!warnings.empty())
      std::fprintf(stderr, "needle_controller: warning: %s\n", warnings.c_str());
  }
  const control::ConfigError config_error = controller.configure(setup.controller);
  if (config_error != control::ConfigError::kNone) {
    std::fprintf(stderr, "needle_controller: configuration refused: %s\n",
                 control::describe(config_error));
    return false;
  }
  return true;
}

// Where the insertion's cycle loop ended: cycles run and the last cycle's time.
struct CycleLoopEnd {
  std::uint64_t cycles = 0;
  double now_s = 0.0;
};

// The insertion's control cycles, each logged to cycles.csv, until the duration, a signal or a
// start-up watchdog failure.
CycleLoopEnd run_control_cycles(const SessionOptions& o, const std::atomic<bool>& stop,
                                double start_s, control::Controller& controller,
                                hal::CanControllerIo& io, LoggedBus& bus, StartUpWatch& watch) {
  hal::MonotonicClock stage_clock;
  TelemetryLogWriter log(o.log_dir + "/cycles.csv");
  CycleClock clock(o.lockstep, start_s);
  watch.start_s = start_s;
  const auto cycles = static_cast<std::uint64_t>(std::llround(o.duration_s / kTs));
  std::uint64_t k = 0;
  double now_s = 0.0;
  for (; k < cycles && !stop.load(); ++k) {
    double lateness_us = 0.0;
    now_s = clock.next(k, lateness_us);
    bus.cycle_time_s = now_s;
    const hal::CycleResult r = hal::run_control_cycle(io, controller, now_s, &stage_clock);
    if (clock.overrun())
      controller.report_deadline_miss();  // k in a row: hold, then stop (supervisor)
    const control::Telemetry& tel = controller.telemetry();
    log.write({tel, r.compute_us, lateness_us, clock.overrun()});
    if (!watch.check(o, now_s, io.robot_health(), tel)) break;
    if (o.progress && k % 200 == 0) progress_line(tel);
  }
  if (o.progress) std::fprintf(stderr, "\n");
  log.flush();
  return {k, now_s};
}

// The summary's "exit": why the insertion ended.
std::string insertion_exit(const StartUpWatch& watch, const control::Telemetry& tel,
                           bool stopped_by_signal) {
  const bool fault_stop = tel.mode == control::Mode::kFaultStop;
  return !watch.failure.empty() ? "start-up: " + watch.failure
         : fault_stop           ? std::string("fault stop: ") + control::reason_name(tel.reason)
         : stopped_by_signal    ? "stopped by signal"
                                : "duration reached";
}

// summary.json and the closing lines on stderr after the controlled stop.
void report_insertion_end(const ProductSetup& setup, const SessionOptions& o,
                          const control::Controller& controller, const hal::RobotInterface& robot,
                          const LoggedBus& bus, const std::string& exit, std::uint64_t cycles,
                          bool disabled) {
  const control::Telemetry& tel = controller.telemetry();
  const bool fault_stop = tel.mode == control::Mode::kFaultStop;
  nlohmann::json s = health_json(robot.health(), bus.socket->counters());
  s["exit"] = exit;
  s["cycles"] = cycles;
  s["bus_log_lines"] = bus.log->lines();
  s["drives_disabled_at_stop"] = disabled;
  s["supervisor_final_state"] = control::mode_name(tel.mode);
  s["supervisor_final_reason"] = control::reason_name(tel.reason);
  s["transitions"] = transitions_json(controller.supervisor());
  write_summary(o, s);
  std::fprintf(stderr,
               "needle_controller: %s after %llu cycles; final %s (%s); frames lost %llu, receive "
               "drops %llu\n",
               exit.c_str(), static_cast<unsigned long long>(cycles), control::mode_name(tel.mode),
               control::reason_name(tel.reason),
               static_cast<unsigned long long>(s["frames_lost"].get<std::uint64_t>()),
               static_cast<unsigned long long>(bus.socket->counters().rx_dropped));
  if (fault_stop && tel.reason == control::Reason::kDeadlineMiss)
    std::fprintf(stderr,
                 "needle_controller: FAULT STOP: the control loop overran its %.0f ms period %u "
                 "cycles in a row "
                 "(drives braked). This host cannot keep the loop in real time now (cycles.csv: "
                 "deadline_miss, "
                 "lateness_us): unload it, allow SCHED_FIFO (root or CAP_SYS_NICE), or use "
                 "--lockstep with a simulator.\n",
                 kTs * 1e3, setup.controller.supervisor.deadline_miss_stop_cycles);
}

}  // namespace

int run_insertion(const ProductSetup& setup, const SessionOptions& o,
                  const std::atomic<bool>& stop) {
  std::filesystem::create_directories(o.log_dir);
  control::Controller& controller = control::controller_instance();
  if (!configure_controller(setup, o, controller)) return kExitUsage;
  LoggedBus bus;
  if (!open_bus(o, bus)) return kExitBus;
  hal::RobotInterface robot(*bus.log, robot_config(o));
  if (robot.start_up() != hal::HardwareReturn::kOk) {
    std::fprintf(
        stderr,
        "needle_controller: CANopen start-up failed on %s (every node's boot-up within %.1f s, "
        "then its SDO configuration)\n",
        o.interface.c_str(), o.boot_timeout_s);
    write_summary(o, {{"exit", "start-up failed"}});
    return kExitStartUp;
  }
  const double start_s = o.acknowledge_faults ? acknowledge_drive_faults(robot, o.lockstep) : 0.0;
  robot.request_enable(true);
  hal::CanControllerIo io(robot);
  io.set_enable_requested(true);
  StartUpWatch watch;
  const CycleLoopEnd end = run_control_cycles(o, stop, start_s, controller, io, bus, watch);
  // Controlled stop: drives disabled (holding brakes), nodes pre-operational.
  double now_s = end.now_s + kTs;
  const bool disabled = robot.shut_down(now_s) == hal::HardwareReturn::kOk;
  const control::Telemetry& tel = controller.telemetry();
  const std::string exit = insertion_exit(watch, tel, stop.load());
  report_insertion_end(setup, o, controller, robot, bus, exit, end.cycles, disabled);
  if (!watch.failure.empty()) return kExitStartUp;
  return tel.mode == control::Mode::kFaultStop ? kExitFaultStop : kExitOk;
}

int record_tracker(const SessionOptions& o, const RecordOptions& record,
                   const std::atomic<bool>& stop) {
  std::filesystem::create_directories(o.log_dir);
  LoggedBus bus;
  if (!open_bus(o, bus)) return kExitBus;
  hal::RobotInterface robot(*bus.log, robot_config(o));
  if (robot.start_up() != hal::HardwareReturn::kOk) {
    std::fprintf(stderr, "needle_controller record: CANopen start-up failed on %s\n",
                 o.interface.c_str());
    return kExitStartUp;
  }
  robot.request_enable(false);  // the arm stays braked while the patient is recorded
  hal::CanControllerIo io(robot);
  io.set_enable_requested(false);
  CycleClock clock(o.lockstep);
  const Eigen::Matrix3d target_rotation = gp::rotation_from_abc_deg(record.target_abc_deg);
  codegen::Trace trace;
  trace.has_angles = true;
  trace.comments.push_back(
      " needle_controller record on " + o.interface +
      ": tracker samples relative to the registered target pose (mm, KUKA A B C deg)");
  const auto cycles = static_cast<std::uint64_t>(std::llround(o.duration_s / kTs));
  double now_s = 0.0;
  std::uint64_t invalid = 0;
  for (std::uint64_t k = 0; k < cycles && !stop.load(); ++k) {
    double lateness_us = 0.0;
    now_s = clock.next(k, lateness_us);
    bus.cycle_time_s = now_s;
    io.begin_cycle(now_s);
    io.write(control::TorqueCommand{});  // zero torque, drives disabled
    io.end_cycle();
    control::TrackerMeasurement m;
    while (io.next_tracker_sample(m)) {
      if (!m.valid || (!trace.t_s.empty() && m.t_s <= trace.t_s.back())) {
        ++invalid;
        continue;
      }
      const Eigen::Vector3d d_mm = (m.position_m - record.target_position_m) * 1e3;
      const Eigen::Vector3d abc =
          gp::abc_deg_from_rotation(m.rotation * target_rotation.transpose());
      trace.t_s.push_back(m.t_s);
      trace.position_mm.push_back({d_mm(0), d_mm(1), d_mm(2)});
      trace.abc_deg.push_back({abc(0), abc(1), abc(2)});
    }
  }
  now_s += kTs;
  robot.shut_down(now_s);
  if (trace.size() < 2) {
    std::fprintf(stderr,
                 "needle_controller record: only %zu valid tracker samples: no trace written\n",
                 trace.size());
    return kExitStartUp;
  }
  codegen::write_trace_file(trace, record.trace_file);
  std::fprintf(
      stderr,
      "needle_controller record: %zu samples over %.1f s (%llu invalid or out of order) -> %s\n",
      trace.size(), trace.t_s.back() - trace.t_s.front(), static_cast<unsigned long long>(invalid),
      record.trace_file.c_str());
  write_summary(o, {{"exit", "recorded"}, {"samples", trace.size()}, {"invalid", invalid}});
  return kExitOk;
}

}  // namespace needle::app
