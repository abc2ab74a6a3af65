#pragma once
// From the GP's horizon prediction to the CLIK's input.
//
// gp::HorizonPrediction (firmware/gp/motion_predictor.hpp) holds, per horizon point, the target's
// coordinates relative to p_goal in the TRACKER frame: x, y, z offset in mm and the rotation
// vector of R_rel = R R_goal^T in deg (firmware/gp/pose_coordinates.hpp), with their rates per
// second. The CLIK wants the same motion in the ROBOT BASE frame in m and rad. With the
// registration rotation R_bt (tracker axes in base coordinates) both the offset and the rotation
// vector map as vectors: dp_b = R_bt dp_t, and R_bt exp([theta]x) R_bt^T = exp([R_bt theta]x).
// Both sides compose the rotation on the left (R = exp([theta]x) R_goal), so no other change.
#include <Eigen/Core>

#include "firmware/clik/clik_types.hpp"
#include "firmware/gp/motion_predictor.hpp"

namespace needle::clik {

// False (motion untouched) if the prediction is not finite, its step is not kSamplePeriod_s or
// the rotation is not a rotation.
bool motion_from_gp_prediction(const gp::HorizonPrediction& prediction,
                               const Eigen::Matrix3d& tracker_to_base_rotation,
                               PredictedTargetMotion& motion);

}  // namespace needle::clik
