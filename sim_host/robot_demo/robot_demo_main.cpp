// Robot-model demo: prints the LBR Med 7 R800 needle-tip pose, Jacobian conditioning and the
// gravity torques of the controller's model and of the simulator's "true" parameter set at a few
// configurations, including the singular ones. A first look at the model before the closed loop.
#include <Eigen/SVD>
#include <cstdio>

#include "firmware/robot/dynamics.hpp"
#include "firmware/robot/dynamics_parameters.hpp"
#include "firmware/robot/joint_limits.hpp"
#include "firmware/robot/kinematics.hpp"

namespace {

using needle::robot::JointVector;

struct NamedConfiguration {
  const char* name;
  JointVector q_deg;
};

void print_configuration(const NamedConfiguration& c, const needle::robot::Pose& flange_to_tip) {
  const JointVector q_rad = c.q_deg * (needle::robot::kPi / 180.0);
  const needle::robot::Pose tip = needle::robot::tool_pose(q_rad, flange_to_tip);
  const Eigen::Vector3d abc_deg =
      needle::robot::euler_zyx_abc_rad(tip.rotation) * (180.0 / needle::robot::kPi);
  const auto jacobian = needle::robot::geometric_jacobian(q_rad, flange_to_tip);
  Eigen::JacobiSVD<needle::robot::Jacobian> svd(jacobian);
  const auto& sigma = svd.singularValues();
  int rank = 0;
  for (int i = 0; i < sigma.size(); ++i) rank += sigma(i) > 1e-9 ? 1 : 0;
  const JointVector g_model =
      needle::robot::gravity_torque(needle::robot::med7_cad_parameters(), q_rad);
  const JointVector g_truth =
      needle::robot::gravity_torque(needle::robot::iiwa7_parameters(), q_rad);

  std::printf("\n%s  q = [", c.name);
  for (int j = 0; j < 7; ++j) std::printf("%s%.0f", j ? ", " : "", c.q_deg(j));
  std::printf("] deg\n");
  std::printf("  needle tip  p = (%.4f, %.4f, %.4f) m   A,B,C = (%.2f, %.2f, %.2f) deg\n",
              tip.position_m.x(), tip.position_m.y(), tip.position_m.z(), abc_deg.x(), abc_deg.y(),
              abc_deg.z());
  std::printf("  Jacobian    rank %d, smallest singular value %.2e, largest %.3f\n", rank, sigma(5),
              sigma(0));
  std::printf("  gravity Nm  model (Med 7 CAD) [");
  for (int j = 0; j < 7; ++j) std::printf("%s%7.2f", j ? " " : "", g_model(j));
  std::printf("]\n              truth (iiwa 7)    [");
  for (int j = 0; j < 7; ++j) std::printf("%s%7.2f", j ? " " : "", g_truth(j));
  std::printf("]\n");
}

}  // namespace

int main() {
  // Needle: 150 mm straight along the flange z axis (the tool the planner's default file uses).
  needle::robot::Pose flange_to_tip = needle::robot::identity_pose();
  flange_to_tip.position_m = Eigen::Vector3d(0.0, 0.0, 0.150);

  std::printf(
      "KUKA LBR Med 7 R800 model: standard DH, a_i = 0, d = (0.340, 0, 0.400, 0, 0.400, 0, 0.126) "
      "m\n");
  std::printf("needle tip 150 mm beyond the flange along its z axis\n");
  const NamedConfiguration configurations[] = {
      {"home, needle down", (JointVector() << 0, 30, 0, -90, 0, 60, 0).finished()},
      {"over the patient", (JointVector() << 20, 45, -10, -75, 5, 60, 15).finished()},
      {"q = 0 (stretched, singular)", JointVector::Zero()},
      {"q4 = 0 (elbow stretched)", (JointVector() << 10, 30, -10, 0, 20, 40, 0).finished()},
  };
  for (const auto& c : configurations) print_configuration(c, flange_to_tip);

  const auto& limits = needle::robot::lbr_med7_limits();
  std::printf("\nlimits  position deg [");
  for (int j = 0; j < 7; ++j)
    std::printf("%s%.0f", j ? " " : "", limits.position_rad(j) * 180.0 / needle::robot::kPi);
  std::printf("]  torque Nm [");
  for (int j = 0; j < 7; ++j) std::printf("%s%.0f", j ? " " : "", limits.torque_Nm(j));
  std::printf("]\n");
  return 0;
}
