#pragma once
// The controller connected straight to the simulated arm, no bus: begin_cycle() hands over the
// tracker samples due (stamped t, delivered at the first cycle at or after t + latency) and the
// plant's joint states; end_cycle() applies the torque at once (brakes while disabled) and
// advances the plant one period.
#include <cstdint>

#include "hal/robot/buffered_io.hpp"
#include "hal/robot/control_cycle.hpp"
#include "sim_host/sim/rigid_body_plant.hpp"
#include "sim_host/sim/target_tracker_source.hpp"

namespace needle::runner {

class DirectPlantIo final : public hal::CycleIo {
 public:
  DirectPlantIo(sim::RigidBodyPlant& plant, sim::TargetTrackerSource& tracker, double period_s,
                double tracker_rate_hz)
      : plant_(plant),
        tracker_(tracker),
        period_s_(period_s),
        tracker_period_s_(1.0 / tracker_rate_hz) {}

  bool begin_cycle(double now_s) override;
  void end_cycle() override;

  bool read_joints(control::JointMeasurements& out) override { return buffer_.read_joints(out); }
  bool next_tracker_sample(control::TrackerMeasurement& out) override {
    return buffer_.next_tracker_sample(out);
  }
  control::BusHealth health() override { return buffer_.health(); }
  void write(const control::TorqueCommand& command) override { buffer_.write(command); }

 private:
  sim::RigidBodyPlant& plant_;
  sim::TargetTrackerSource& tracker_;
  double period_s_, tracker_period_s_;
  std::uint64_t next_sample_ = 0;
  hal::BufferedIo buffer_;
};

}  // namespace needle::runner
