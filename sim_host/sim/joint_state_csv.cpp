#include "sim_host/sim/joint_state_csv.hpp"

#include <charconv>
#include <stdexcept>

namespace needle::sim {
namespace {

void put(std::ofstream& out, double v) {
  char buffer[32];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, v);
  out << ',';
  out.write(buffer, r.ptr - buffer);
}

}  // namespace

JointStateCsv::JointStateCsv(const std::string& path) : out_(path) {
  if (!out_) throw std::runtime_error(path + ": cannot open the joint-state CSV for writing");
  out_ << "t_s";
  for (const char* name : {"q%_rad", "qd%_rad_s", "tau%_Nm", "tau_link%_Nm"}) {
    for (int j = 1; j <= kJoints; ++j) {
      std::string column = name;
      column.replace(column.find('%'), 1, std::to_string(j));
      out_ << ',' << column;
    }
  }
  out_ << ",brakes\n";
}

void JointStateCsv::write(const RigidBodyPlant& plant) {
  char t[32];
  const auto r = std::to_chars(t, t + sizeof t, plant.time_s());
  out_.write(t, r.ptr - t);
  for (int j = 0; j < kJoints; ++j) put(out_, plant.state().q_rad(j));
  for (int j = 0; j < kJoints; ++j) put(out_, plant.state().qd_rad_s(j));
  for (int j = 0; j < kJoints; ++j) put(out_, plant.applied_torque_Nm()(j));
  for (int j = 0; j < kJoints; ++j) put(out_, plant.link_torque_Nm()(j));
  unsigned brakes = 0;
  for (int j = 0; j < kJoints; ++j) brakes |= (plant.brake_engaged(j) ? 1u : 0u) << j;
  out_ << ',' << brakes << '\n';
  ++rows_;
}

}  // namespace needle::sim
