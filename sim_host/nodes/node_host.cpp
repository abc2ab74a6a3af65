#include "sim_host/nodes/node_host.hpp"

#include <chrono>
#include <cmath>

#include "firmware/can/bus_layout.hpp"
#include "firmware/robot/joint_limits.hpp"

namespace needle::sim {

std::array<DriveParameters, kJoints> lbr_drive_parameters() {
  std::array<DriveParameters, kJoints> p{};
  for (std::size_t j = 0; j < p.size(); ++j)
    p[j].max_torque_Nm = robot::lbr_med7::kTorqueLimit_Nm[j];
  return p;
}

NodeHost::NodeHost(hal::CanPort& port, DrivePlant& plant, TrackerSource& tracker_source,
                   NodeHostConfig config)
    : port_(port), plant_(plant), config_(config) {
  for (int j = 0; j < kJoints; ++j) {
    drives_[static_cast<std::size_t>(j)] = std::make_unique<DriveNode>(
        can::node_of_joint(j), port_, plant_, config_.drives[static_cast<std::size_t>(j)]);
  }
  tracker_ = std::make_unique<TrackerNode>(port_, tracker_source, config_.tracker_rate_hz);
  wall_origin_s_ = wall_s();
  unix_minus_steady_s_ =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count() -
      wall_origin_s_;
  batch_unix_us_ =
      static_cast<std::int64_t>(std::llround((wall_origin_s_ + unix_minus_steady_s_) * 1e6));
}

double NodeHost::wall_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void NodeHost::power_on() {
  for (auto& d : drives_) d->power_on(now_s_);
  tracker_->power_on(now_s_);
}

void NodeHost::handle(const can::CanFrame& frame) {
  ++counters_.frames;
  const bool sync = frame.id == can::cia301::kSyncCobId;
  if (sync) {
    ++counters_.syncs;
    // Real time: node time is the wall clock read once per batch of frames (run_once).
    if (config_.clock == ClockMode::kLockstep) now_s_ += config_.period_s;
    // The plant has its own time: node time also moves on every poll in real time, so the
    // interval since the last frame seen would cover only a fraction of the wall time.
    plant_.advance(now_s_ - plant_time_s_);
    plant_time_s_ = now_s_;
  }
  // The tracker's samples due at this SYNC go out before the drives answer it: a master that
  // returns once the joint feedback is complete has them too, so lockstep runs are
  // deterministic (otherwise thread timing decides in which cycle a sample arrives).
  if (sync) tracker_->produce(now_s_);
  bool taken = false;
  for (auto& d : drives_) taken = d->on_frame(frame, now_s_) || taken;
  taken = tracker_->on_frame(frame, now_s_) || taken;
  if (!taken) ++counters_.unexpected;
  if (sync) {
    for (auto& d : drives_) d->on_time(now_s_);
    tracker_->on_time(now_s_);
  }
}

bool NodeHost::run_once(std::int64_t timeout_us) {
  bool any = false;
  const bool readable = port_.wait_readable(timeout_us);
  // One clock read per batch: under User-Mode Linux each read is a trapped system call (~30 us).
  const bool real_time = config_.clock == ClockMode::kRealTime;
  if (real_time) {
    const double wall = wall_s();
    now_s_ = wall - wall_origin_s_;
    batch_unix_us_ = static_cast<std::int64_t>(std::llround((wall + unix_minus_steady_s_) * 1e6));
  }
  if (readable) {
    hal::ReceivedFrame rx;
    for (int i = 0; i < 256 && port_.receive(rx); ++i) {
      handle(rx.frame);
      any = true;
    }
  }
  if (real_time) {
    for (auto& d : drives_) d->on_time(now_s_);
    tracker_->on_time(now_s_);
    // A gateway streams on its own clock: samples go out when due, not only at a SYNC (and
    // none piles up while the tracker waits for NMT start).
    tracker_->produce(now_s_);
  }
  return any;
}

}  // namespace needle::sim
