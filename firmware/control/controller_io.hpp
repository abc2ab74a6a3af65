#pragma once
// The controller's view of the hardware: decoded joint states, tracker samples and bus health in,
// joint torques out. The firmware defines the interface; the host (hal RobotInterface over CAN,
// or a direct simulator connection) implements it. Implementations must not block and must not
// allocate: step() calls them once per cycle.
#include <Eigen/Core>
#include <cstdint>

#include "firmware/can/cia402.hpp"
#include "firmware/common/dimensions.hpp"
#include "firmware/robot/types.hpp"

namespace needle::control {

// Joint states sampled at this cycle's SYNC.
struct JointMeasurements {
  robot::JointVector q_rad = robot::JointVector::Zero();
  robot::JointVector qd_rad_s = robot::JointVector::Zero();
  robot::JointVector torque_Nm = robot::JointVector::Zero();  // joint torque sensors
  bool complete = false;  // every drive's feedback of this cycle arrived and passed its checks
  bool drives_enabled = false;  // every drive in Operation enabled (following torque commands)
  // Each drive's last validated statusword state (CiA 402), when the host reads it; hosts that
  // report only drives_enabled leave drive_states_known false.
  bool drive_states_known = false;
  can::cia402::DriveState drive_state[kJoints] = {};
};

// One tracker sample: the target's pose in the robot base frame (the tracker is registered to it).
struct TrackerMeasurement {
  double t_s = 0.0;  // measurement time on the tracker clock (unwrapped)
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  bool valid = false;  // the tracker's own flag (marker visible, fit ok)
};

struct BusHealth {
  bool bus_off = false;
  bool heartbeat_lost = false;   // any node's heartbeat older than its timeout
  bool drive_emergency = false;  // an EMCY (other than "no error") arrived since the last cycle
  // Two senders on one identifier: a frame with the counter of one already taken but other
  // content (can::RejectCounters::conflicting, drives' TPDOs or the tracker's frames).
  bool rogue_sender = false;
  std::uint64_t frames_lost = 0;  // cumulative: missing feedback, decode rejects, receive overflow
  // The last command was not sent whole (port refused a frame, or a value was refused and the
  // drives were sent "quick stop" instead).
  bool command_not_sent = false;
};

struct TorqueCommand {
  robot::JointVector torque_Nm = robot::JointVector::Zero();
  bool enable = false;  // false: drives disabled (brakes engage), torque ignored
};

// Interfaces without a public virtual destructor: nothing is ever deleted through them, and a
// virtual one makes every implementation emit a deleting destructor that references operator
// delete (and with it malloc/free on the bare-metal target, which the image symbol check rejects).
class ControllerIo {
 public:
  // This cycle's joint states. False if nothing usable arrived (the controller then holds).
  virtual bool read_joints(JointMeasurements& out) = 0;
  // Takes the oldest tracker sample that arrived since the last call; false when none is left.
  virtual bool next_tracker_sample(TrackerMeasurement& out) = 0;
  virtual BusHealth health() = 0;
  virtual void write(const TorqueCommand& command) = 0;

 protected:
  ~ControllerIo() = default;
};

// Monotonic time source for the per-stage timing (host: steady clock; target: cycle counter).
class StageClock {
 public:
  virtual std::int64_t now_ns() = 0;

 protected:
  ~StageClock() = default;
};

}  // namespace needle::control
