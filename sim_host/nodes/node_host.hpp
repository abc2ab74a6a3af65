#pragma once
// Hosts the simulated bus nodes (seven drives, the tracker) on one CAN port and keeps their
// clock. Lockstep: node time advances by exactly one period per SYNC, and the plant with it,
// so a run is deterministic however slow the machine (User-Mode Linux). Real time: node time
// is the wall clock (read once per batch of frames), and each SYNC advances the plant to the
// node time of that SYNC (the plant keeps its own time, so it covers the wall time whatever else
// moved the node clock); the tracker sends its samples when due, SYNC or not.
#include <array>
#include <cstdint>
#include <memory>

#include "firmware/common/dimensions.hpp"
#include "hal/port/can_port.hpp"
#include "sim_host/nodes/drive_node.hpp"
#include "sim_host/nodes/drive_plant.hpp"
#include "sim_host/nodes/tracker_node.hpp"

namespace needle::sim {

enum class ClockMode { kLockstep, kRealTime };

struct NodeHostConfig {
  ClockMode clock = ClockMode::kLockstep;
  double period_s = kSamplePeriod_s;
  std::array<DriveParameters, kJoints> drives{};
  double tracker_rate_hz = 60.0;
};

// Axis torque limits of the LBR Med 7 (robot::lbr_med7::kTorqueLimit_Nm): A1..A7.
std::array<DriveParameters, kJoints> lbr_drive_parameters();

struct HostCounters {
  std::uint64_t frames = 0;
  std::uint64_t syncs = 0;
  std::uint64_t unexpected = 0;  // frames no node takes (unknown identifiers, others' traffic)
};

class NodeHost {
 public:
  NodeHost(hal::CanPort& port, DrivePlant& plant, TrackerSource& tracker_source,
           NodeHostConfig config);

  void power_on();
  // Waits up to timeout_us for frames and handles all that are waiting. Returns false if none came.
  bool run_once(std::int64_t timeout_us);

  double now_s() const { return now_s_; }
  // Real time: the wall clock (Unix time) [us] read for the current batch of frames, so a log can
  // stamp every frame of the batch without another clock read.
  std::int64_t batch_unix_us() const { return batch_unix_us_; }
  // Time the plant has been advanced to (the node time of the last SYNC).
  double plant_time_s() const { return plant_time_s_; }
  const HostCounters& counters() const { return counters_; }
  DriveNode& drive(int joint) { return *drives_[static_cast<std::size_t>(joint)]; }
  TrackerNode& tracker() { return *tracker_; }

 private:
  void handle(const can::CanFrame& frame);
  double wall_s() const;

  hal::CanPort& port_;
  DrivePlant& plant_;
  NodeHostConfig config_;
  std::array<std::unique_ptr<DriveNode>, kJoints> drives_;
  std::unique_ptr<TrackerNode> tracker_;
  double now_s_ = 0.0;
  double plant_time_s_ = 0.0;
  double wall_origin_s_ = 0.0;
  double unix_minus_steady_s_ = 0.0;
  std::int64_t batch_unix_us_ = 0;
  HostCounters counters_;
};

}  // namespace needle::sim
