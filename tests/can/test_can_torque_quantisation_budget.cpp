// Does the torque command's quantisation spoil the error budget (1 mm, 0.1 deg)? A bias of half
// a unit on every axis, the worst case when the arm holds still, is rejected by the paper's
// loop (per-joint discrete LQR of the double integrator, Q = diag(1e6, 2e-3), R = 2e-3,
// Ts = 5 ms, as the unconstrained MPC) with a steady joint error M^-1 tau_q / k_p. Mapped to the
// tip with the geometric Jacobian and the mass matrix of KDL (tests/data/lbr_kdl_oracle.json)
// at its three configurations, summed with the worst signs. The robot's rotor inertia, absent
// from the link model, only lowers these figures.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>

#include "firmware/can/bus_layout.hpp"
#include "firmware/can/codec.hpp"
#include "tests/support/test_data.hpp"

namespace needle::can {
namespace {

// 1 / k_p of the discrete LQR: steady position error per unit acceleration disturbance.
double lqr_position_error_per_unit_acceleration() {
  const double Ts = kSamplePeriod_s;
  Eigen::Matrix2d A;
  A << 1, Ts, 0, 1;
  const Eigen::Vector2d B(Ts * Ts / 2, Ts);
  const Eigen::Matrix2d Q = Eigen::Vector2d(1e6, 2e-3).asDiagonal();
  const double R = 2e-3;
  Eigen::Matrix2d P = Q;
  for (int i = 0; i < 200000; ++i) {
    const Eigen::RowVector2d K = (B.transpose() * P * A) / (R + B.dot(P * B));
    const Eigen::Matrix2d next = Q + A.transpose() * P * (A - B * K);
    const bool converged = (next - P).cwiseAbs().maxCoeff() < 1e-12 * P.cwiseAbs().maxCoeff();
    P = next;
    if (converged) break;
  }
  const Eigen::RowVector2d K = (B.transpose() * P * A) / (R + B.dot(P * B));
  const Eigen::Vector2d x = (Eigen::Matrix2d::Identity() - (A - B * K)).partialPivLu().solve(B);
  return x(0);
}

// The largest encode/decode error of the target torque over a fine sweep (measured, not assumed).
double measured_half_unit_Nm() {
  double worst = 0.0;
  for (double t = -176.0; t <= 176.0; t += 0.000137) {
    CanFrame f;
    DriveTorqueCommand back;
    if (encode(DriveTorqueCommand{1, 0x0F, t, 1}, f) != CodecStatus::kOk ||
        decode(f, back) != CodecStatus::kOk) {
      ADD_FAILURE() << t;
      return 1.0;
    }
    worst = std::max(worst, std::fabs(back.target_torque_Nm - t));
  }
  return worst;
}

struct TipError {
  double position_m = 0.0, rotation_deg = 0.0;
};

TipError worst_tip_error(const Eigen::Matrix<double, 7, 1>& torque_error_Nm) {
  const double per_accel = lqr_position_error_per_unit_acceleration();
  TipError worst;
  const nlohmann::json oracle = test::load_json("lbr_kdl_oracle.json");
  for (const auto& config : oracle["configs"]) {
    const Eigen::MatrixXd M = test::to_matrix(config["mass_matrix"]);
    const Eigen::MatrixXd J = test::to_matrix(config["jacobian_geometric"]);
    const Eigen::MatrixXd G =
        (J * M.inverse()).cwiseAbs() * torque_error_Nm.asDiagonal() * per_accel;
    const Eigen::VectorXd sum = G.rowwise().sum();
    worst.position_m = std::max(worst.position_m, sum.head(3).norm());
    worst.rotation_deg = std::max(worst.rotation_deg, sum.tail(3).norm() * 180.0 / M_PI);
  }
  return worst;
}

TEST(CanTorqueQuantisation, LoopGainOfThePapersWeights) {
  // k_p = 1 / error-per-acceleration ~ 1.33e4 s^-2 for Q = 1e6, R = 2e-3 (continuous limit
  // sqrt(Q/R) = 2.2e4 s^-2, lowered by the 5 ms sampling).
  const double kp = 1.0 / lqr_position_error_per_unit_acceleration();
  EXPECT_GT(kp, 1.0e4);
  EXPECT_LT(kp, std::sqrt(1e6 / 2e-3));
}

TEST(CanTorqueQuantisation, MilliNewtonMetreCommandKeepsTheBudget) {
  const double half_unit = measured_half_unit_Nm();
  EXPECT_LE(half_unit, 0.5 * scale::kTargetTorque_Nm + 1e-12);
  const TipError ours = worst_tip_error(Eigen::Matrix<double, 7, 1>::Constant(half_unit));
  std::printf("target torque in 1 mNm: tip %.2f um, %.4f deg (budget 1 mm, 0.1 deg)\n",
              ours.position_m * 1e6, ours.rotation_deg);
  EXPECT_LT(ours.position_m, 0.01e-3) << "below 1 % of the 1 mm budget";
  EXPECT_LT(ours.rotation_deg, 0.01) << "below 10 % of the 0.1 deg budget";
}

TEST(CanTorqueQuantisation, PerMilleOfRatedTorqueWouldNot) {
  // CiA 402 0x6071: per mille of the rated torque (176/176/110/110/110/40/40 Nm).
  Eigen::Matrix<double, 7, 1> half_unit;
  half_unit << 0.088, 0.088, 0.055, 0.055, 0.055, 0.020, 0.020;
  const TipError per_mille = worst_tip_error(half_unit);
  std::printf("target torque in per mille: tip %.2f um, %.4f deg\n", per_mille.position_m * 1e6,
              per_mille.rotation_deg);
  EXPECT_GT(per_mille.rotation_deg, 0.1)
      << "the profile's unit alone would exceed the orientation budget";
}

}  // namespace
}  // namespace needle::can
