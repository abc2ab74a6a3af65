// Robot model timings: FK, Jacobians, RNE, M(q) and the drive model, next to a baseline
// (a 7x7 matrix-vector product) measured in the same run so machine drift can be read off.
#include <benchmark/benchmark.h>

#include <array>
#include <random>

#include "firmware/robot/dynamics.hpp"
#include "firmware/robot/joint_limits.hpp"
#include "firmware/robot/kinematics.hpp"

namespace {

using needle::robot::JointMatrix;
using needle::robot::JointVector;

constexpr int kStates = 64;

struct States {
  std::array<JointVector, kStates> q, qd, qdd;
  needle::robot::Pose tool;
  States() {
    std::mt19937 engine(42);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    const auto& limits = needle::robot::lbr_med7_limits();
    for (int n = 0; n < kStates; ++n) {
      for (int j = 0; j < needle::kJoints; ++j) {
        q[n](j) = 0.9 * limits.position_rad(j) * unit(engine);
        qd[n](j) = limits.velocity_rad_s(j) * unit(engine);
        qdd[n](j) = limits.acceleration_rad_s2(j) * unit(engine);
      }
    }
    tool = needle::robot::make_pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, 0.2));
  }
};

const States& states() {
  static const States s;
  return s;
}

const needle::robot::DynamicsParameters& model() { return needle::robot::med7_cad_parameters(); }

void BM_Baseline_JointMatrixTimesVector(benchmark::State& state) {
  const States& s = states();
  const JointMatrix m = JointMatrix::Random();
  int n = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(JointVector(m * s.q[n]));
    n = (n + 1) % kStates;
  }
}
BENCHMARK(BM_Baseline_JointMatrixTimesVector);

#define NEEDLE_ROBOT_BENCH(name, expression) \
  void name(benchmark::State& state) {       \
    const States& s = states();              \
    int n = 0;                               \
    for (auto _ : state) {                   \
      auto result = (expression);            \
      benchmark::DoNotOptimize(result);      \
      n = (n + 1) % kStates;                 \
    }                                        \
  }                                          \
  BENCHMARK(name)

NEEDLE_ROBOT_BENCH(BM_FlangePose, needle::robot::flange_pose(s.q[n]));
NEEDLE_ROBOT_BENCH(BM_ToolPose, needle::robot::tool_pose(s.q[n], s.tool));
NEEDLE_ROBOT_BENCH(BM_GeometricJacobian, needle::robot::geometric_jacobian(s.q[n], s.tool));
NEEDLE_ROBOT_BENCH(BM_AnalyticJacobianZyx, needle::robot::analytic_jacobian_zyx(s.q[n], s.tool));
NEEDLE_ROBOT_BENCH(BM_ToolKinematics, needle::robot::tool_kinematics(s.q[n], s.tool));
NEEDLE_ROBOT_BENCH(BM_OrientationError,
                   needle::robot::orientation_error_rad(
                       needle::robot::flange_pose(s.q[n]).rotation,
                       needle::robot::flange_pose(s.q[(n + 1) % kStates]).rotation));
NEEDLE_ROBOT_BENCH(BM_InverseDynamicsRne,
                   needle::robot::inverse_dynamics(model(), s.q[n], s.qd[n], s.qdd[n]));
NEEDLE_ROBOT_BENCH(BM_MassMatrixCrba, needle::robot::mass_matrix(model(), s.q[n]));
NEEDLE_ROBOT_BENCH(BM_CoriolisTimesQd, needle::robot::coriolis_times_qd(model(), s.q[n], s.qd[n]));
NEEDLE_ROBOT_BENCH(BM_GravityTorque, needle::robot::gravity_torque(model(), s.q[n]));
NEEDLE_ROBOT_BENCH(BM_BiasTorque, needle::robot::bias_torque(model(), s.q[n], s.qd[n]));
NEEDLE_ROBOT_BENCH(BM_FrictionTorque, needle::robot::friction_torque(model(), s.qd[n]));
NEEDLE_ROBOT_BENCH(BM_InverseDynamicsWithDrives,
                   needle::robot::inverse_dynamics_with_drives(model(), s.q[n], s.qd[n], s.qdd[n]));
NEEDLE_ROBOT_BENCH(BM_ForwardDynamics,
                   needle::robot::forward_dynamics(model(), s.q[n], s.qd[n], s.qdd[n]));

}  // namespace

BENCHMARK_MAIN();
