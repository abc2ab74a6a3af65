#pragma once
// needle_controller's two sessions on a SocketCAN bus (can0 on a robot, vcan0 against lbr_sim):
//   run_insertion: CANopen start-up (NMT boot-ups, SDO configuration, NMT start), the CiA 402
//     enable sequence, then the control cycle at Ts until the duration ends or a stop is asked
//     (SIGINT/SIGTERM), then a controlled stop: drives disabled (holding brakes on), nodes
//     pre-operational. Start-up watchdogs: drives enabled and a valid tracker sample within
//     their timeouts, else the same controlled stop and an error.
//   record_tracker: the same start-up with the drives left disabled (brakes on); writes the
//     tracker's samples relative to the registered target pose as a trace (gp_fit's input).
// Logs (log_dir): cycles.csv (hal/app/telemetry_log.hpp), bus.log (candump -L format, every
// frame the controller sent or received; receive-queue overflows counted in the summary),
// summary.json (health counters, supervisor transitions, exit reason).
#include <atomic>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "hal/app/product_setup.hpp"

namespace needle::app {

struct SessionOptions {
  std::string interface = "can0";
  bool lockstep = false;  // the simulator advances one period per SYNC (lbr_sim --clock lockstep)
  double duration_s = 40.0;         // cycle time to run for
  std::string log_dir;              // required
  double boot_timeout_s = 5.0;      // NMT boot-ups of every node
  double enable_timeout_s = 3.0;    // cycle time for every drive to reach Operation enabled
  double tracker_timeout_s = 3.0;   // cycle time for the first valid tracker sample
  bool acknowledge_faults = false;  // operator's decision: reset drive faults at start-up
  int cpu = -1;                     // pin to this CPU (real time)
  int priority = 80;                // SCHED_FIFO priority (real time)
  // Real time: how long a cycle waits for the drives' feedback of its SYNC (the commands must
  // still go out before the next SYNC). A slow bus host (User-Mode Linux: ~2.5 ms median round
  // trip, p90 ~3.1 ms measured) needs more than the default.
  std::int64_t feedback_timeout_us = 3000;
  bool progress = true;
};

// Exit codes of needle_controller.
inline constexpr int kExitOk = 0;
inline constexpr int kExitUsage = 1;      // bad files or options
inline constexpr int kExitBus = 2;        // the interface cannot be opened
inline constexpr int kExitStartUp = 3;    // nodes did not boot / drives did not enable / no tracker
inline constexpr int kExitFaultStop = 4;  // the supervisor ended in fault stop

// Returns the exit code; `stop` is set by the signal handler. Writes summary.json either way.
int run_insertion(const ProductSetup& setup, const SessionOptions& options,
                  const std::atomic<bool>& stop);

struct RecordOptions {
  Eigen::Vector3d target_position_m =
      Eigen::Vector3d::Zero();  // registered target (the path's goal)
  Eigen::Vector3d target_abc_deg = Eigen::Vector3d::Zero();
  std::string trace_file;
};
int record_tracker(const SessionOptions& options, const RecordOptions& record,
                   const std::atomic<bool>& stop);

}  // namespace needle::app
