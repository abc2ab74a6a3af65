#include "firmware/mpc/face_riccati.hpp"

namespace needle::mpc::detail {

// The face problem is an LQ problem of the double integrator x = (q, qd), x_{k+1} = A x_k + B d_k,
// A = [1 Ts; 0 1], B = (Ts^2/2, Ts), x_0 = 0: stage weights diag(2 w_q + rho_q, 2 w_qd + rho_qd)
// on x_1..x_N (the rows, H = 2 (Gamma' W Gamma + w_u I)), rho_e (1, c_e)'(1, c_e) on x_N (the
// braking rows b_e = q_N + c_e qd_N), 2 w_u on each free d_k and the linear term g_k d_k. The
// cost-to-go 1/2 x'P x + p'x is carried backwards; a free stage minimises over d_k (pivot
// h = 2 w_u + B'P B > 0), a fixed one has d_k = 0. The pivots are those of an LDL' factorisation
// of the face Hessian, so all positive iff it is positive definite.
// The backward pass carries P and p together; solve_face repeats the p part with the kept gains
// and pivots. Both then run the closed loop forwards.
namespace {
void forward_pass(const FaceFactor& factor, const double (&feedforward)[kN],
                  HorizonInputs& direction) {
  constexpr double kB1 = 0.5 * kTs * kTs, kB2 = kTs;
  double q = 0.0, qd = 0.0;
  for (int k = 0; k < kN; ++k) {
    const double d = factor.gain_q[k] * q + factor.gain_qd[k] * qd + feedforward[k];
    direction(k) = d;
    q += kTs * qd + kB1 * d;
    qd += kB2 * d;
  }
}
}  // namespace

bool factor_and_solve_face(const RowPenalties& rho, const bool (&fixed)[kN],
                           const HorizonInputs& gradient, HorizonInputs& direction,
                           FaceFactor& factor) {
  constexpr double kB1 = 0.5 * kTs * kTs, kB2 = kTs;
  const double r = 2.0 * gen::kInputWeight;
  double p11 = 2.0 * gen::kWeightQ[kN - 1] + rho.q[kN - 1], p12 = 0.0;
  double p22 = 2.0 * gen::kWeightQd[kN - 1] + rho.qd[kN - 1];
  for (int e = 0; e < kBrakingRows; ++e) {
    const double c = gen::kBrakingLookahead_s[e];
    p11 += rho.braking[e];
    p12 += rho.braking[e] * c;
    p22 += rho.braking[e] * c * c;
  }
  double s1 = 0.0, s2 = 0.0;  // p
  double feedforward[kN];
  for (int k = kN - 1; k >= 0; --k) {
    // A'P A and A'p of the stage after k.
    const double a12 = p11 * kTs + p12;
    const double a22 = (p11 * kTs + 2.0 * p12) * kTs + p22;
    const double t2 = s1 * kTs + s2;
    if (fixed[k]) {
      factor.gain_q[k] = factor.gain_qd[k] = factor.inverse_pivot[k] = feedforward[k] = 0.0;
      p12 = a12;
      p22 = a22;
      s2 = t2;
    } else {
      const double beta1 = kB1 * p11 + kB2 * p12, beta2 = kB1 * p12 + kB2 * p22;  // B'P
      const double h = r + kB1 * beta1 + kB2 * beta2;
      if (!(h > 0.0)) return false;
      const double c1 = beta1, c2 = beta1 * kTs + beta2;  // B'P A
      const double l = gradient(k) + kB1 * s1 + kB2 * s2;
      const double inverse_h = 1.0 / h;  // one divide per stage, not three
      factor.inverse_pivot[k] = inverse_h;
      factor.gain_q[k] = -c1 * inverse_h;
      factor.gain_qd[k] = -c2 * inverse_h;
      feedforward[k] = -l * inverse_h;
      p11 += factor.gain_q[k] * c1;  // P - c'c / h
      p12 = a12 + factor.gain_q[k] * c2;
      p22 = a22 + factor.gain_qd[k] * c2;
      s1 += factor.gain_q[k] * l;  // A'p - c' l / h
      s2 = t2 + factor.gain_qd[k] * l;
    }
    if (k > 0) {  // the stage weights of x_k
      p11 += 2.0 * gen::kWeightQ[k - 1] + rho.q[k - 1];
      p22 += 2.0 * gen::kWeightQd[k - 1] + rho.qd[k - 1];
    }
  }
  forward_pass(factor, feedforward, direction);
  return true;
}

void solve_face(const FaceFactor& factor, const HorizonInputs& gradient, HorizonInputs& direction) {
  constexpr double kB1 = 0.5 * kTs * kTs, kB2 = kTs;
  double s1 = 0.0, s2 = 0.0;  // p
  double feedforward[kN];
  for (int k = kN - 1; k >= 0; --k) {
    const double t2 = s1 * kTs + s2;  // A'p
    if (factor.inverse_pivot[k] == 0.0) {
      feedforward[k] = 0.0;
      s2 = t2;
    } else {
      const double l = gradient(k) + kB1 * s1 + kB2 * s2;
      feedforward[k] = -l * factor.inverse_pivot[k];
      s1 += factor.gain_q[k] * l;  // A'p - c' l / h
      s2 = t2 + factor.gain_qd[k] * l;
    }
  }
  forward_pass(factor, feedforward, direction);
}

bool face_newton_direction(const RowPenalties& rho, const bool (&fixed)[kN],
                           const HorizonInputs& gradient, HorizonInputs& direction) {
  FaceFactor factor;
  return factor_and_solve_face(rho, fixed, gradient, direction, factor);
}

}  // namespace needle::mpc::detail
