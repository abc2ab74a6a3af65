#include "firmware/robot/kinematics.hpp"

#include <cmath>

#include "firmware/robot/dh_parameters.hpp"

namespace needle::robot {

namespace {

// Base-frame z axes and origins of DH frames 0..6 (frame i-1 carries joint i), and the flange.
struct DhChain {
  Eigen::Matrix<double, 3, kJoints> joint_axes;
  Eigen::Matrix<double, 3, kJoints> joint_origins_m;
  Pose flange;
};

DhChain dh_chain(const JointVector& q_rad) {
  DhChain chain;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  for (int i = 0; i < kJoints; ++i) {
    const DhRow& row = kLbrMed7Dh[static_cast<std::size_t>(i)];
    chain.joint_axes.col(i) = rotation.col(2);
    chain.joint_origins_m.col(i) = origin;
    const double cq = std::cos(q_rad(i));
    const double sq = std::sin(q_rad(i));
    Eigen::Matrix3d link_rotation;
    link_rotation << cq, -sq * row.cos_alpha, sq * row.sin_alpha,  //
        sq, cq * row.cos_alpha, -cq * row.sin_alpha,               //
        0.0, row.sin_alpha, row.cos_alpha;
    const Eigen::Vector3d link_offset(row.a_m * cq, row.a_m * sq, row.d_m);
    origin += rotation * link_offset;
    rotation = rotation * link_rotation;
  }
  chain.flange = Pose{rotation, origin};
  return chain;
}

Jacobian jacobian_at_point(const DhChain& chain, const Eigen::Vector3d& point_m) {
  Jacobian jacobian;
  for (int i = 0; i < kJoints; ++i) {
    const Eigen::Vector3d axis = chain.joint_axes.col(i);
    jacobian.block<3, 1>(0, i) = axis.cross(point_m - chain.joint_origins_m.col(i));
    jacobian.block<3, 1>(3, i) = axis;
  }
  return jacobian;
}

}  // namespace

Pose flange_pose(const JointVector& q_rad) { return dh_chain(q_rad).flange; }

Pose tool_pose(const JointVector& q_rad, const Pose& flange_to_tool) {
  return compose(flange_pose(q_rad), flange_to_tool);
}

ToolKinematics tool_kinematics(const JointVector& q_rad, const Pose& flange_to_tool) {
  const DhChain chain = dh_chain(q_rad);
  ToolKinematics result;
  result.pose = compose(chain.flange, flange_to_tool);
  result.geometric_jacobian = jacobian_at_point(chain, result.pose.position_m);
  return result;
}

Jacobian geometric_jacobian(const JointVector& q_rad, const Pose& flange_to_tool) {
  return tool_kinematics(q_rad, flange_to_tool).geometric_jacobian;
}

Jacobian analytic_jacobian_zyx(const JointVector& q_rad, const Pose& flange_to_tool) {
  const ToolKinematics kinematics = tool_kinematics(q_rad, flange_to_tool);
  const Eigen::Vector3d abc = euler_zyx_abc_rad(kinematics.pose.rotation);
  Jacobian analytic = kinematics.geometric_jacobian;
  analytic.bottomRows<3>() =
      angular_velocity_to_zyx_rates(abc) * kinematics.geometric_jacobian.bottomRows<3>();
  return analytic;
}

}  // namespace needle::robot
