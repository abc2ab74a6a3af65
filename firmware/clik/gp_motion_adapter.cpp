#include "firmware/clik/gp_motion_adapter.hpp"

#include <cmath>

#include "firmware/robot/pose.hpp"

namespace needle::clik {

namespace {
constexpr double kMetresPerMillimetre = 1e-3;
constexpr double kRadiansPerDegree = robot::kPi / 180.0;
}  // namespace

bool motion_from_gp_prediction(const gp::HorizonPrediction& prediction, const Eigen::Matrix3d& r_bt,
                               PredictedTargetMotion& motion) {
  if (!prediction.mean.allFinite() || !prediction.mean_rate.allFinite()) return false;
  if (!(std::abs(prediction.step_s - kSamplePeriod_s) <= 1e-12)) return false;
  if (!robot::is_valid_pose(robot::Pose{r_bt, Eigen::Vector3d::Zero()}, 1e-9)) return false;
  for (int k = 0; k < kHorizonPoints; ++k) {
    const auto mean = prediction.mean.col(k);
    const auto rate = prediction.mean_rate.col(k);
    motion.mean.row(k).head<3>() = (r_bt * mean.head<3>() * kMetresPerMillimetre).transpose();
    motion.mean.row(k).tail<3>() = (r_bt * mean.tail<3>() * kRadiansPerDegree).transpose();
    motion.rate.row(k).head<3>() = (r_bt * rate.head<3>() * kMetresPerMillimetre).transpose();
    motion.rate.row(k).tail<3>() = (r_bt * rate.tail<3>() * kRadiansPerDegree).transpose();
  }
  return true;
}

}  // namespace needle::clik
