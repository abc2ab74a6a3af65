#pragma once
// The closed loop on the host: the controller (the firmware's static instance) against the
// simulated LBR, either directly (plant and tracker called in-process, no bus: the controller's
// torque acts at once) or over CAN (in-process bus or vcan0) with the CANopen master
// (hal::RobotInterface) on this thread and the simulator's nodes on another. Lockstep (the
// simulator advances one period per SYNC, deterministic) or real time (absolute-time
// clock_nanosleep at Ts).
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "firmware/control/controller_io.hpp"
#include "firmware/control/telemetry.hpp"
#include "sim_host/runner/run_setup.hpp"
#include "sim_host/sim/target_tracker_source.hpp"

namespace needle::runner {

enum class Bus { kDirect, kInProcess, kVcan0 };
const char* bus_name(Bus bus);

// What the loop knows of a cycle besides the controller's telemetry (operator display).
struct CycleContext {
  double truth_t_s = 0.0;                           // simulator time of this cycle's measurement
  const sim::TargetTrackerSource* truth = nullptr;  // noise-free target (simulation only)
  control::BusHealth bus;                           // as given to step() (direct: all healthy)
};

struct LoopOptions {
  Bus bus = Bus::kInProcess;
  bool lockstep = true;
  double duration_s = 40.0;
  std::string out_dir;   // run.csv, summary.json, transitions.txt
  bool progress = true;  // a status line on stderr every simulated second
  std::string label;     // shown in the progress line ("predictive", "reactive")
  // Lockstep: how long (wall time) read() waits for a SYNC's feedback before counting it
  // missing. Long by default (a loaded host must not fake losses); fault runs that lose frames on
  // purpose shorten it, since every lost feedback frame costs this much wall time.
  std::int64_t lockstep_feedback_timeout_us = 500000;
  bool write_run_csv = true;  // false: run.csv keeps only its header (soaks)
  // Called right before and after every controller step() (tests: allocation counting).
  std::function<void()> before_step, after_step;
  // Called once per cycle after the recorder, outside step() (operator display: publish, pace).
  std::function<void(const control::Telemetry&, const CycleContext&)> on_cycle;
};

// Runs the loop and writes the run's files; returns the summary (also in out_dir/summary.json).
// Throws std::runtime_error when the bus or the simulator cannot be brought up.
nlohmann::json run_closed_loop(RunSetup& setup, const LoopOptions& options);

// SCHED_FIFO and mlockall where permitted; returns the warnings (empty when both worked).
std::string enter_real_time_scheduling(int priority = 80);

}  // namespace needle::runner
