#pragma once
// The controller's I/O over CANopen (hal::RobotInterface on any CanPort: SocketCAN can0/vcan0 or
// the in-process bus). begin_cycle(): SYNC, the drives' feedback, the tracker samples (32-bit
// microsecond stamps unwrapped, quaternion to rotation matrix) and the bus health the supervisor
// judges (EMCY since the last cycle, a second sender on an identifier, heartbeats, bus-off,
// frames lost). end_cycle(): the enable request when the controller changes it, then the torques.
#include <cstdint>

#include "hal/robot/buffered_io.hpp"
#include "hal/robot/control_cycle.hpp"
#include "hal/robot/robot_interface.hpp"

namespace needle::hal {

// Every frame the cycle could not use: missing feedback, decode rejects, receive overflow,
// failed sends, incomplete tracker samples.
std::uint64_t frames_lost(const RobotHealth& health);

class CanControllerIo final : public CycleIo {
 public:
  // `robot` must be started (start_up()); the drives are asked to enable at the first cycle's
  // command if the controller asks for it.
  explicit CanControllerIo(RobotInterface& robot) : robot_(robot) {}

  bool begin_cycle(double now_s) override;
  void end_cycle() override;

  // Sets what the drives were last asked for (the caller's own request_enable()).
  void set_enable_requested(bool enabled) { enable_requested_ = enabled; }
  const RobotHealth& robot_health() const { return health_; }
  const control::BusHealth& bus_health() const { return bus_health_; }
  const control::TorqueCommand& command() const { return buffer_.command(); }
  std::uint64_t tracker_overflows() const { return buffer_.tracker_overflows(); }

  // ---- ControllerIo (called by step) ----
  bool read_joints(control::JointMeasurements& out) override { return buffer_.read_joints(out); }
  bool next_tracker_sample(control::TrackerMeasurement& out) override {
    return buffer_.next_tracker_sample(out);
  }
  control::BusHealth health() override { return buffer_.health(); }
  void write(const control::TorqueCommand& command) override { buffer_.write(command); }

 private:
  void take_tracker_samples();
  void judge_bus_health();

  RobotInterface& robot_;
  BufferedIo buffer_;
  RobotHealth health_;
  control::BusHealth bus_health_;
  std::uint32_t last_stamp_us_ = 0;
  bool have_stamp_ = false;
  double stamp_s_ = 0.0;
  std::uint32_t emcy_seen_ = 0;
  bool enable_requested_ = true;
  bool command_not_sent_ = false;  // the last robot_.write() failed
};

// A tracker sample's pose as the controller takes it (rotation matrix from the unit quaternion).
control::TrackerMeasurement tracker_measurement(const std::array<double, 3>& position_m,
                                                const std::array<double, 4>& quaternion_wxyz,
                                                double t_s, bool valid);

}  // namespace needle::hal
