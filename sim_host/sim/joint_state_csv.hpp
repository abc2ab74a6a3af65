#pragma once
// CSV log of the simulated arm, one row per plant advance (one SYNC period):
//   t_s, q1_rad..q7_rad, qd1_rad_s..qd7_rad_s, tau1_Nm..tau7_Nm (motor torque after saturation),
//   tau_link1_Nm..tau_link7_Nm (link-side torque, what the torque sensors measure without
//   noise), brakes (bit j set: joint j+1 braked). True state, not the quantised measurement.
#include <fstream>
#include <string>

#include "sim_host/sim/rigid_body_plant.hpp"

namespace needle::sim {

class JointStateCsv {
 public:
  // Throws std::runtime_error if the file cannot be written.
  explicit JointStateCsv(const std::string& path);
  void write(const RigidBodyPlant& plant);
  std::uint64_t rows() const { return rows_; }
  void flush() { out_.flush(); }

 private:
  std::ofstream out_;
  std::uint64_t rows_ = 0;
};

}  // namespace needle::sim
