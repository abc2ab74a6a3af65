#pragma once
// Closed-loop inverse kinematics over the MPC horizon (the paper's reference generation):
//   qd_r = J+(q_r) (v_d + K e) + (I - J+ J) z,   z = qd_path + Kn (q_path - q_r)
// with e = (p_d - p(q_r), orientation_error(R_d, R(q_r))) and (v_d, w_d) the composed
// Cartesian reference (target_motion.hpp). J is the geometric tool Jacobian (rows v, w): its
// angular rows match the rotation-vector orientation error, so the error dynamics are
// de/dt = -K e without the ZYX-rate map and its gimbal lock (J_A = diag(I, E^-1) J carries the
// same information wherever E is invertible). Near singularities J+ is replaced by damped least
// squares (damped_least_squares.hpp) and the loss of accuracy is reported.
//
// Integration: Heun / trapezoid at h = Ts over the kHorizonPoints points,
//   q~ = q_k + h qd_k,  q_{k+1} = q_k + h/2 (qd_k + f(q~, t_{k+1})),  qd_{k+1} = f(q_{k+1},
//   t_{k+1}), qdd_k = (qd_{k+1} - qd_k) / h,
// so (q_r, qd_r, qdd_r) satisfy the MPC's integrator chain (see HorizonReference). Cost:
// 1 + 30 (1 + corrector_iterations) kinematics + DLS evaluations.
//
// Fixed-size storage only, bounded loops, no heap.
#include "firmware/clik/clik_parameters.hpp"
#include "firmware/clik/clik_types.hpp"

namespace needle::clik {

// One horizon starting at q_start. Validates every input first; on kInvalidInput `reference`
// and `diagnostics` are left untouched.
ClikStatus generate_horizon(const ClikParameters& parameters, const JointVector& q_start,
                            const PathWindow& path, const PredictedTargetMotion& motion,
                            HorizonReference& reference, HorizonDiagnostics& diagnostics);

// Input checks used by generate_horizon (exposed for the supervisor and for tests).
bool is_valid_path_window(const ClikParameters& parameters, const PathWindow& path);
bool is_valid_motion(const ClikParameters& parameters, const PredictedTargetMotion& motion);

// Cycle-to-cycle generation: each horizon starts at the previous horizon's point 1 (the point
// the reference reached one Ts later), so q_r,0 never jumps and qd_r,0 changes only through
// what the new prediction changed. The caller advances the path window by one sample per call.
// After kInvalidInput nothing advances (the start point stays one cycle behind): the supervisor
// holds and calls reset() with the measured joint position before generating again.
class HorizonGenerator {
 public:
  explicit HorizonGenerator(const ClikParameters& parameters);

  // The next horizon starts at q_start (first cycle, after a hold or a skipped cycle).
  // Returns false (and stays un-started) for a non-finite or out-of-limit q_start.
  bool reset(const JointVector& q_start);

  ClikStatus generate(const PathWindow& path, const PredictedTargetMotion& motion,
                      HorizonReference& reference, HorizonDiagnostics& diagnostics);

  bool started() const { return started_; }
  const ClikParameters& parameters() const { return parameters_; }

 private:
  ClikParameters parameters_;
  bool started_ = false;
  bool has_previous_ = false;
  JointVector next_start_q_rad_ = JointVector::Zero();
  JointVector previous_qd1_rad_s_ = JointVector::Zero();
  CartesianReference previous_reference1_{};
};

}  // namespace needle::clik
