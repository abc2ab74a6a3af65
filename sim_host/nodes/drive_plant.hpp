#pragma once
// The physics behind the simulated drives. One plant stands for the whole arm, because the
// joints are coupled: the drives hand it their motor torques, the node host advances it once per
// period, and the drives read back what their encoders and torque sensors see. The rigid-body
// simulator implements this interface; DecoupledJointPlant below is the minimal stand-in.
#include <array>

#include "firmware/common/dimensions.hpp"

namespace needle::sim {

struct JointMeasurement {
  double position_rad = 0.0;
  double velocity_rad_s = 0.0;
  double torque_Nm = 0.0;  // joint torque sensor
};

class DrivePlant {
 public:
  virtual ~DrivePlant() = default;
  // Motor torque of `joint` (0-based) from now until the next advance().
  virtual void apply_torque(int joint, double torque_Nm) = 0;
  // Holding brake: engaged while the drive's power stage is off.
  virtual void set_brake(int joint, bool engaged) = 0;
  virtual JointMeasurement read(int joint) const = 0;
  // Integrates the arm over dt_s (one SYNC period in lockstep).
  virtual void advance(double dt_s) = 0;
};

// Seven independent joints: inertia * qdd = tau - viscous * qd; an engaged brake holds the joint.
// Integrated exactly for constant torque over each step (no integrator error to discuss).
class DecoupledJointPlant final : public DrivePlant {
 public:
  struct Joint {
    double inertia_kg_m2 = 0.5;
    double viscous_Nm_s_rad = 0.2;
  };
  DecoupledJointPlant();
  explicit DecoupledJointPlant(const std::array<Joint, kJoints>& joints);

  void apply_torque(int joint, double torque_Nm) override;
  void set_brake(int joint, bool engaged) override;
  JointMeasurement read(int joint) const override;
  void advance(double dt_s) override;

  void set_state(int joint, double position_rad, double velocity_rad_s);
  const Joint& joint(int j) const { return joints_[static_cast<std::size_t>(j)]; }

 private:
  std::array<Joint, kJoints> joints_;
  std::array<double, kJoints> position_{}, velocity_{}, torque_{};
  std::array<bool, kJoints> brake_{};
};

}  // namespace needle::sim
