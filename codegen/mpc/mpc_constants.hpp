#pragma once
// Offline computation of every constant the firmware's tracking MPC uses (host tool).
// Per joint: double integrator x = (q, qd), u = qdd, ZOH with period Ts, horizon N, condensed
// in the inputs U = (u_0..u_{N-1}); V(U) = 0.5 U'HU + f'U + c (see firmware/mpc/joint_qp.hpp).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>

#include "firmware/common/dimensions.hpp"

namespace needle::codegen::mpc {

inline constexpr int kJoints = needle::kJoints;

// The inputs file (codegen/mpc/mpc_problem.json), parsed and validated.
struct ProblemInputs {
  double sample_period_s = 0.0;
  int horizon = 0;
  double q_weight = 0.0, qd_weight = 0.0;                    // Q = diag(q_weight, qd_weight)
  double input_weight = 0.0;                                 // R
  double q_terminal_weight = 0.0, qd_terminal_weight = 0.0;  // Qf
  std::array<double, kJoints> q_max_rad{}, qd_max_rad_per_s{}, qdd_max_rad_per_s2{};
  double margin_q_rad = 0.0, margin_qd_rad_per_s = 0.0, margin_qdd_rad_per_s2 = 0.0;
  double penalty_conditioning =
      0.0;  // rho_i * (s_i' H^-1 s_i): outer-loop contraction ~ 1/(1+this)
  int max_newton_iterations = 0;
  int max_outer_iterations = 0;
  double primal_tolerance = 0.0;
  double stationarity_tolerance = 0.0;
  double certified_relative_suboptimality =
      0.0;  // run-time certificate target (qp_certificate.hpp)
  double certified_absolute_suboptimality = 0.0;
  double fgm_suboptimality = 0.0;  // a-priori FGM target, absolute, in units of V
  int braking_rows =
      0;  // terminal braking rows |q_N + c_e qd_N| <= q_max + d_e (firmware/mpc/README.md)
};

// Bumped when the generator's arithmetic or output format changes (enters the inputs hash).
inline constexpr const char* kGeneratorVersion = "needle_mpc_codegen 3";

// Parses and validates the JSON text; returns false with a message on bad input. Ts_s, N and the
// joint limits (before margins) must equal the firmware's one definition of each
// (firmware/common/dimensions.hpp, firmware/robot/joint_limits.hpp): a file that disagrees is
// refused.
bool parse_inputs(const std::string& json_text, ProblemInputs& out, std::string& error);

// FNV-1a 64-bit hash of a byte string (the inputs file + the generator version).
std::uint64_t fnv1a64(const std::string& bytes);

struct CondensedConstants {
  int n = 0;                         // horizon N
  Eigen::MatrixXd gamma_q, gamma_v;  // N x N: q_{k+1}, qd_{k+1} = free response + Gamma(k,:) U
  Eigen::VectorXd weight_q,
      weight_qd;            // N: weights of the predicted x_1..x_N (Q up to N-1, Qf at N)
  Eigen::MatrixXd hessian;  // H = 2 (Gq'Wq Gq + Gv'Wv Gv + R I)
  Eigen::MatrixXd hessian_inverse;
  Eigen::VectorXd
      penalty;  // 2N + K: rows interleaved (q_1, qd_1, ..., q_N, qd_N), then the K braking rows
  // Terminal braking rows e = 0..K-1: |q_N + c_e qd_N| <= q_max_j + d_je. c_e = (e + 1) c_max / K
  // (seconds, the same for every joint), c_max = max_j qd_max_j / a_j; d_je from continuity of the
  // piecewise-linear braking bound phi_j(v) = max_e (c_e v - d_je) (its slope on the segment
  // [a_j c_{e-1}, a_j c_e] is c_e >= v / a_j, which makes the terminal set invariant).
  Eigen::VectorXd braking_lookahead_s;  // K
  Eigen::MatrixXd braking_offset_rad;   // kJoints x K
  double lipschitz = 0.0;               // lambda_max(H)
  double strong_convexity = 0.0;        // lambda_min(H)
  // Fast-gradient certificate (Richter et al. 2012, derivation in certified_fgm_iterations):
  // gradient steps so that a start anywhere in joint j's input box reaches
  // V - V*_box <= fgm_suboptimality for every admissible state and reference.
  double fgm_momentum = 0.0;  // (sqrt L - sqrt mu) / (sqrt L + sqrt mu)
  std::array<int, kJoints> fgm_certified_iterations{};
};

// Gradient steps of the FGM (one projected gradient step, then k FGM steps) that certify
// V - V*_box <= eps from any start in the box |u| <= a: smallest 1 + k with
// (1 - sqrt(mu/L))^k * L/2 * 4 N a^2 <= eps.
int certified_fgm_iterations(double lipschitz, double strong_convexity, int horizon,
                             double input_limit, double eps);

CondensedConstants condense(const ProblemInputs& in);

// Renders the generated header (constexpr tables, GENERATED - DO NOT EDIT, inputs hash).
std::string render_header(const ProblemInputs& in, const CondensedConstants& c,
                          std::uint64_t inputs_hash);

}  // namespace needle::codegen::mpc
