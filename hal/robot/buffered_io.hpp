#pragma once
// The controller's I/O buffers, ros2_control style: the cycle's I/O (hal/robot/can_controller_io
// over CAN, or a direct simulator connection) happens outside step(); step() only reads and
// writes these buffers (no system call, no allocation inside it).
#include <array>

#include "firmware/control/controller_io.hpp"

namespace needle::hal {

class BufferedIo final : public control::ControllerIo {
 public:
  static constexpr int kTrackerCapacity = 32;

  // ---- host side (before / after step) ----
  void set_joints(const control::JointMeasurements& joints, bool available) {
    joints_ = joints;
    joints_available_ = available;
  }
  // False (sample dropped, counted) when the buffer is full.
  bool push_tracker_sample(const control::TrackerMeasurement& sample);
  void set_health(const control::BusHealth& health) { health_ = health; }
  const control::TorqueCommand& command() const { return command_; }
  bool command_written() const { return written_; }
  void clear_command_flag() { written_ = false; }
  std::uint64_t tracker_overflows() const { return overflows_; }

  // ---- ControllerIo (called by step) ----
  bool read_joints(control::JointMeasurements& out) override;
  bool next_tracker_sample(control::TrackerMeasurement& out) override;
  control::BusHealth health() override { return health_; }
  void write(const control::TorqueCommand& command) override {
    command_ = command;
    written_ = true;
  }

 private:
  control::JointMeasurements joints_;
  bool joints_available_ = false;
  std::array<control::TrackerMeasurement, kTrackerCapacity> tracker_{};
  int head_ = 0, size_ = 0;
  std::uint64_t overflows_ = 0;
  control::BusHealth health_;
  control::TorqueCommand command_;
  bool written_ = false;
};

}  // namespace needle::hal
