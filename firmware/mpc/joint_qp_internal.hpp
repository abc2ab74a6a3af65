#pragma once
// Shared pieces of the joint QP solver (joint_qp.cpp, projected_newton.cpp,
// active_set_polish.cpp): constants, the augmented-Lagrangian point and its evaluation
// (augmented_lagrangian.cpp), and the small helpers every stage uses. Included only from
// firmware/mpc.
#include <Eigen/Core>
#include <cmath>

#include "firmware/mpc/joint_qp.hpp"

namespace needle::mpc::detail {

namespace gen = generated;
inline constexpr int kN = kHorizon;
inline constexpr double kTs = gen::kSamplePeriod_s;

using RowMajorHessian = Eigen::Map<const Eigen::Matrix<double, kN, kN, Eigen::RowMajor>>;

inline double clamp(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }
// std::fmax(acc, v) for a non-NaN accumulator (a NaN v is ignored, as by fmax), inlined: libm's
// fmax was a call per row and input.
inline double max_of(double acc, double v) { return v > acc ? v : acc; }

// Row i of S (q rows use Gamma_q, qd rows Gamma_v, braking rows Gamma_q + c_e Gamma_v of stage N);
// only entries 0..row_stage(i) are non-zero.
inline double row_entry(int row, int input) {
  const int k = row_stage(row);
  if (input > k) return 0.0;
  if (row >= kStageRows)
    return gen::kGammaQ[k * kN + input] +
           gen::kBrakingLookahead_s[row - kStageRows] * gen::kGammaV[k * kN + input];
  return (row % 2 == 0) ? gen::kGammaQ[k * kN + input] : gen::kGammaV[k * kN + input];
}

inline HorizonInputs project_box(const HorizonInputs& u, double a) {
  return u.cwiseMax(-a).cwiseMin(a);
}

// Augmented Lagrangian of the state rows at U: value (without constants), gradient, rows.
struct AlPoint {
  HorizonInputs u;
  HorizonRows rows;    // s(U)
  HorizonRows excess;  // z - Pi(z), z = s + y / rho
  HorizonInputs gradient;
  double value = 0.0;
};

// The augmented Lagrangian (penalties rho_rows, multipliers y) and its gradient at u. y enters
// only as y / rho (y_over_rho: computed once per multiplier or penalty update, not per row and
// evaluation: a double-precision divide is many times slower than a multiply on FPUs such as the
// Cortex-M7's).
void evaluate(const JointProblem& p, const HorizonRows& rho_rows, const HorizonRows& y_over_rho,
              const HorizonInputs& u, AlPoint& pt);

// max |projected gradient| over the input box.
double projected_gradient_norm(const HorizonInputs& u, const HorizonInputs& g, double a);

// max(|s_i| - m_i) over the state rows.
double max_row_violation(const HorizonRows& rows, const HorizonRows& limit);

}  // namespace needle::mpc::detail
