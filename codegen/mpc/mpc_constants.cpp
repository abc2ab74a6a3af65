#include "codegen/mpc/mpc_constants.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "firmware/robot/joint_limits.hpp"

namespace needle::codegen::mpc {
namespace {

constexpr double kPi = robot::kPi;

bool read_number(const nlohmann::json& j, const char* key, double& out, std::string& error) {
  if (!j.contains(key) || !j[key].is_number()) {
    error = std::string("missing or non-numeric field '") + key + "'";
    return false;
  }
  out = j[key].get<double>();
  if (!std::isfinite(out)) {
    error = std::string("non-finite field '") + key + "'";
    return false;
  }
  return true;
}

bool read_joint_array(const nlohmann::json& j, const char* key, std::array<double, kJoints>& out,
                      std::string& error) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != kJoints) {
    error = std::string("field '") + key + "' must be an array of 7 numbers";
    return false;
  }
  for (int i = 0; i < kJoints; ++i) {
    const auto& v = j[key][static_cast<std::size_t>(i)];
    if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() <= 0.0) {
      error = std::string("field '") + key + "' must hold positive finite numbers";
      return false;
    }
    out[static_cast<std::size_t>(i)] = v.get<double>();
  }
  return true;
}

std::string fmt(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

std::string fmt_message(double v) {  // for error messages: 0.005, not 0.0050000000000000001
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.15g", v);
  return buffer;
}

bool same_value(double file_value, double firmware_value) {
  return std::fabs(file_value - firmware_value) <= 1e-12 * std::fabs(firmware_value);
}

// Joint limits in the file (before margins) against their one definition in the firmware; the
// MPC's limits may only be tightened, by the margin_* fields.
bool limits_agree(const char* key, const std::array<double, kJoints>& file_values,
                  const std::array<double, kJoints>& firmware_values, double firmware_to_file,
                  const char* firmware_name, std::string& error) {
  for (std::size_t k = 0; k < kJoints; ++k) {
    const double expected = firmware_values[k] * firmware_to_file;
    if (same_value(file_values[k], expected)) continue;
    error = std::string(key) + "[" + std::to_string(k) + "] = " + fmt_message(file_values[k]) +
            " differs from the firmware's " + fmt_message(expected) +
            " (robot::lbr_med7::" + firmware_name +
            ", firmware/robot/joint_limits.hpp); tighten the MPC with a margin instead";
    return false;
  }
  return true;
}

// Ts, N and the joint limits are defined once, in the firmware; the file must repeat them exactly.
bool agrees_with_firmware(double ts_s, int horizon, const std::array<double, kJoints>& q_deg,
                          const std::array<double, kJoints>& qd_deg,
                          const std::array<double, kJoints>& qdd, std::string& error) {
  if (!same_value(ts_s, needle::kSamplePeriod_s)) {
    error = "Ts_s = " + fmt_message(ts_s) +
            " s differs from the controller's Ts, kSamplePeriod_s = " +
            fmt_message(needle::kSamplePeriod_s) + " s (firmware/common/dimensions.hpp)";
    return false;
  }
  if (horizon != needle::kHorizonSteps) {
    error = "N = " + std::to_string(horizon) +
            " differs from kHorizonSteps = " + std::to_string(needle::kHorizonSteps) +
            " (firmware/common/dimensions.hpp)";
    return false;
  }
  const double to_deg = 180.0 / kPi;
  return limits_agree("q_max_deg", q_deg, robot::lbr_med7::kPositionLimit_rad, to_deg,
                      "kPositionLimit_rad", error) &&
         limits_agree("qd_max_deg_per_s", qd_deg, robot::lbr_med7::kVelocityLimit_rad_s, to_deg,
                      "kVelocityLimit_rad_s", error) &&
         limits_agree("qdd_max_rad_per_s2", qdd, robot::lbr_med7::kAccelerationLimit_rad_s2, 1.0,
                      "kAccelerationLimit_rad_s2", error);
}

void emit_array(std::ostringstream& os, const char* name, const Eigen::MatrixXd& m,
                const char* comment) {
  os << "// " << comment << "\n";
  os << "inline constexpr double " << name << "[" << m.size() << "] = {";
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    os << "\n   ";
    for (Eigen::Index c = 0; c < m.cols(); ++c) os << " " << fmt(m(r, c)) << ",";
  }
  os << "\n};\n\n";
}

// The fields read before they are converted: counts read as numbers, limits in file units.
struct UnconvertedFields {
  double horizon = 0, max_newton_iterations = 0, max_outer_iterations = 0, braking_rows = 0;
  std::array<double, kJoints> q_max_deg{}, qd_max_deg_per_s{};
};

// Every numeric field, in the file's documented order (the first one missing is reported).
bool read_fields(const nlohmann::json& j, ProblemInputs& out, UnconvertedFields& raw,
                 std::string& error) {
  return read_number(j, "Ts_s", out.sample_period_s, error) &&
         read_number(j, "N", raw.horizon, error) && read_number(j, "R", out.input_weight, error) &&
         read_joint_array(j, "q_max_deg", raw.q_max_deg, error) &&
         read_joint_array(j, "qd_max_deg_per_s", raw.qd_max_deg_per_s, error) &&
         read_joint_array(j, "qdd_max_rad_per_s2", out.qdd_max_rad_per_s2, error) &&
         read_number(j, "margin_q_rad", out.margin_q_rad, error) &&
         read_number(j, "margin_qd_rad_per_s", out.margin_qd_rad_per_s, error) &&
         read_number(j, "margin_qdd_rad_per_s2", out.margin_qdd_rad_per_s2, error) &&
         read_number(j, "penalty_conditioning", out.penalty_conditioning, error) &&
         read_number(j, "max_newton_iterations", raw.max_newton_iterations, error) &&
         read_number(j, "max_outer_iterations", raw.max_outer_iterations, error) &&
         read_number(j, "primal_tolerance", out.primal_tolerance, error) &&
         read_number(j, "stationarity_tolerance", out.stationarity_tolerance, error) &&
         read_number(j, "certified_relative_suboptimality", out.certified_relative_suboptimality,
                     error) &&
         read_number(j, "certified_absolute_suboptimality", out.certified_absolute_suboptimality,
                     error) &&
         read_number(j, "fgm_suboptimality", out.fgm_suboptimality, error) &&
         read_number(j, "braking_rows", raw.braking_rows, error);
}

// Q and Qf: [position weight, velocity weight] each.
bool read_state_weights(const nlohmann::json& j, ProblemInputs& out, std::string& error) {
  for (const char* key : {"Q", "Qf"}) {
    if (!j.contains(key) || !j[key].is_array() || j[key].size() != 2 || !j[key][0].is_number() ||
        !j[key][1].is_number() || !std::isfinite(j[key][0].get<double>()) ||
        !std::isfinite(j[key][1].get<double>())) {
      error = std::string("field '") + key + "' must be [position weight, velocity weight]";
      return false;
    }
  }
  out.q_weight = j["Q"][0].get<double>();
  out.qd_weight = j["Q"][1].get<double>();
  out.q_terminal_weight = j["Qf"][0].get<double>();
  out.qd_terminal_weight = j["Qf"][1].get<double>();
  return true;
}

// Ts, N and the iteration caps in range; the counts become integers.
bool read_period_and_counts(const UnconvertedFields& raw, ProblemInputs& out, std::string& error) {
  if (!(out.sample_period_s >= 1e-4 && out.sample_period_s <= 1.0)) {
    error = "Ts_s must be in [1e-4, 1] s";
    return false;
  }
  const double n = raw.horizon;
  if (!(n >= 2 && n <= 200) || n != std::floor(n)) {
    error = "N must be an integer in [2, 200]";
    return false;
  }
  const double newton = raw.max_newton_iterations, outer = raw.max_outer_iterations;
  if (!(newton >= 1 && newton <= 1e6 && outer >= 1 && outer <= 1e6)) {
    error = "max_newton_iterations and max_outer_iterations must be in [1, 1e6]";
    return false;
  }
  out.horizon = static_cast<int>(n);
  out.max_newton_iterations = static_cast<int>(newton);
  out.max_outer_iterations = static_cast<int>(outer);
  return true;
}

// The MPC's limits: the file's (in rad) tightened by the margins, each still positive.
bool apply_margins(const UnconvertedFields& raw, ProblemInputs& out, std::string& error) {
  for (int i = 0; i < kJoints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    out.q_max_rad[k] = raw.q_max_deg[k] * kPi / 180.0 - out.margin_q_rad;
    out.qd_max_rad_per_s[k] = raw.qd_max_deg_per_s[k] * kPi / 180.0 - out.margin_qd_rad_per_s;
    out.qdd_max_rad_per_s2[k] -= out.margin_qdd_rad_per_s2;
    if (out.q_max_rad[k] <= 0 || out.qd_max_rad_per_s[k] <= 0 || out.qdd_max_rad_per_s2[k] <= 0) {
      error = "a margin leaves a non-positive limit";
      return false;
    }
  }
  return true;
}

// The invariance proof of the braking rows needs the first look-ahead c_0 >= Ts (an exact stop
// from v <= a Ts travels Ts v / 2 <= c_0 v).
bool braking_look_ahead_covers_ts(const ProblemInputs& in, std::string& error) {
  double c_max = 0.0;
  for (std::size_t k = 0; k < kJoints; ++k)
    c_max = std::max(c_max, in.qd_max_rad_per_s[k] / in.qdd_max_rad_per_s2[k]);
  if (!(c_max / in.braking_rows >= in.sample_period_s)) {
    error = "braking_rows too many: the first braking look-ahead is shorter than Ts";
    return false;
  }
  return true;
}

// Weights, margins, penalty, caps and tolerances: signs the solver and its proofs need.
bool weights_and_tolerances_valid(const ProblemInputs& in, std::string& error) {
  if (!(in.q_weight >= 0 && in.qd_weight >= 0 && in.input_weight > 0 && in.q_terminal_weight >= 0 &&
        in.qd_terminal_weight >= 0)) {
    error = "weights must be >= 0 and R > 0 (strict convexity)";
    return false;
  }
  if (!(in.margin_q_rad >= 0 && in.margin_qd_rad_per_s >= 0 && in.margin_qdd_rad_per_s2 >= 0)) {
    error = "margins must be >= 0";
    return false;
  }
  if (!(in.penalty_conditioning > 0) || in.max_newton_iterations < 1 ||
      in.max_outer_iterations < 1 || !(in.primal_tolerance > 0) ||
      !(in.stationarity_tolerance > 0) || !(in.certified_relative_suboptimality > 0) ||
      !(in.certified_absolute_suboptimality > 0) || !(in.fgm_suboptimality > 0)) {
    error = "penalty, iteration caps and tolerances must be positive";
    return false;
  }
  return true;
}

}  // namespace

bool parse_inputs(const std::string& json_text, ProblemInputs& out, std::string& error) {
  const nlohmann::json j = nlohmann::json::parse(json_text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    error = "inputs are not a JSON object";
    return false;
  }
  UnconvertedFields raw;
  if (!read_fields(j, out, raw, error)) return false;
  const double braking = raw.braking_rows;
  if (!(braking >= 1 && braking <= 16) || braking != std::floor(braking)) {
    error = "braking_rows must be an integer in [1, 16]";
    return false;
  }
  out.braking_rows = static_cast<int>(braking);
  return read_state_weights(j, out, error) && read_period_and_counts(raw, out, error) &&
         agrees_with_firmware(out.sample_period_s, out.horizon, raw.q_max_deg, raw.qd_max_deg_per_s,
                              out.qdd_max_rad_per_s2, error) &&
         apply_margins(raw, out, error) && braking_look_ahead_covers_ts(out, error) &&
         weights_and_tolerances_valid(out, error);
}

std::uint64_t fnv1a64(const std::string& bytes) {
  std::uint64_t h = 1469598103934665603ULL;
  for (const char ch : bytes) {
    h ^= static_cast<unsigned char>(ch);
    h *= 1099511628211ULL;
  }
  return h;
}

CondensedConstants condense(const ProblemInputs& in) {
  CondensedConstants c;
  const int n = in.horizon;
  const double ts = in.sample_period_s;
  c.n = n;
  c.gamma_q = Eigen::MatrixXd::Zero(n, n);
  c.gamma_v = Eigen::MatrixXd::Zero(n, n);
  // x_{k+1} = A^{k+1} x_0 + sum_{i<=k} A^{k-i} B u_i with A^m B = (Ts^2 (m + 1/2), Ts).
  for (int k = 0; k < n; ++k)
    for (int i = 0; i <= k; ++i) {
      c.gamma_q(k, i) = ts * ts * (static_cast<double>(k - i) + 0.5);
      c.gamma_v(k, i) = ts;
    }
  c.weight_q = Eigen::VectorXd::Constant(n, in.q_weight);
  c.weight_qd = Eigen::VectorXd::Constant(n, in.qd_weight);
  c.weight_q(n - 1) = in.q_terminal_weight;  // x_N carries Qf only
  c.weight_qd(n - 1) = in.qd_terminal_weight;
  c.hessian = 2.0 * (c.gamma_q.transpose() * c.weight_q.asDiagonal() * c.gamma_q +
                     c.gamma_v.transpose() * c.weight_qd.asDiagonal() * c.gamma_v +
                     in.input_weight * Eigen::MatrixXd::Identity(n, n));
  c.hessian = 0.5 * (c.hessian + c.hessian.transpose()).eval();
  c.hessian_inverse = c.hessian.ldlt().solve(Eigen::MatrixXd::Identity(n, n));
  c.hessian_inverse = 0.5 * (c.hessian_inverse + c.hessian_inverse.transpose()).eval();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(c.hessian);
  c.strong_convexity = eig.eigenvalues()(0);
  c.lipschitz = eig.eigenvalues()(n - 1);
  // Penalty per state row: rho_i (s_i' H^-1 s_i) = penalty_conditioning, so one multiplier update
  // contracts that row's dual error by ~1/(1+penalty_conditioning) (exact inner solves).
  c.penalty.resize(2 * n);
  for (int k = 0; k < n; ++k) {
    const Eigen::VectorXd sq = c.gamma_q.row(k).transpose(), sv = c.gamma_v.row(k).transpose();
    c.penalty(2 * k) = in.penalty_conditioning / sq.dot(c.hessian_inverse * sq);
    c.penalty(2 * k + 1) = in.penalty_conditioning / sv.dot(c.hessian_inverse * sv);
  }
  // Terminal braking rows (firmware/mpc/README.md, "Terminal braking set").
  const int nb = in.braking_rows;
  double c_max = 0.0;
  for (int j = 0; j < kJoints; ++j)
    c_max = std::max(c_max, in.qd_max_rad_per_s[static_cast<std::size_t>(j)] /
                                in.qdd_max_rad_per_s2[static_cast<std::size_t>(j)]);
  c.braking_lookahead_s.resize(nb);
  c.braking_offset_rad = Eigen::MatrixXd::Zero(kJoints, nb);
  for (int e = 0; e < nb; ++e)
    c.braking_lookahead_s(e) = c_max * static_cast<double>(e + 1) / static_cast<double>(nb);
  for (int j = 0; j < kJoints; ++j)
    for (int e = 1; e < nb; ++e) {
      const double a = in.qdd_max_rad_per_s2[static_cast<std::size_t>(j)];
      c.braking_offset_rad(j, e) = c.braking_offset_rad(j, e - 1) +
                                   (c.braking_lookahead_s(e) - c.braking_lookahead_s(e - 1)) * a *
                                       c.braking_lookahead_s(e - 1);
    }
  c.penalty.conservativeResize(2 * n + nb);
  for (int e = 0; e < nb; ++e) {
    const Eigen::VectorXd sb =
        (c.gamma_q.row(n - 1) + c.braking_lookahead_s(e) * c.gamma_v.row(n - 1)).transpose();
    c.penalty(2 * n + e) = in.penalty_conditioning / sb.dot(c.hessian_inverse * sb);
  }
  const double sqrt_l = std::sqrt(c.lipschitz), sqrt_mu = std::sqrt(c.strong_convexity);
  c.fgm_momentum = (sqrt_l - sqrt_mu) / (sqrt_l + sqrt_mu);
  for (int j = 0; j < kJoints; ++j)
    c.fgm_certified_iterations[static_cast<std::size_t>(j)] = certified_fgm_iterations(
        c.lipschitz, c.strong_convexity, n, in.qdd_max_rad_per_s2[static_cast<std::size_t>(j)],
        in.fgm_suboptimality);
  return c;
}

int certified_fgm_iterations(double lipschitz, double strong_convexity, int horizon,
                             double input_limit, double eps) {
  // Nesterov's constant-step scheme (Introductory Lectures, 2.2.1, scheme (2.2.19), projected as
  // in Richter, Jones, Morari, IEEE TAC 2012): V(U_k) - V* <= (1 - sqrt(mu/L))^k
  // (V(U_0) - V* + mu/2 |U_0 - U*|^2). U_0 = P(z - grad V(z)/L) for a start z in the box, and the
  // projected-gradient inequality V(U_0) - V* <= L/2 (|z - U*|^2 - |U_0 - U*|^2) with mu <= L
  // bounds the bracket by L/2 |z - U*|^2 <= L/2 * 4 N a^2 (the box diameter squared).
  const double initial = 0.5 * lipschitz * 4.0 * horizon * input_limit * input_limit;
  if (initial <= eps) return 1;
  const double rate = 1.0 - std::sqrt(strong_convexity / lipschitz);
  return 1 + static_cast<int>(std::ceil(std::log(eps / initial) / std::log(rate)));
}

std::string render_header(const ProblemInputs& in, const CondensedConstants& c,
                          std::uint64_t inputs_hash) {
  std::ostringstream os;
  char hash_text[24];
  std::snprintf(hash_text, sizeof hash_text, "%016llx",
                static_cast<unsigned long long>(inputs_hash));
  os << "// GENERATED - DO NOT EDIT.\n"
     << "// Made by codegen/mpc (needle_mpc_codegen) from codegen/mpc/mpc_problem.json;\n"
     << "// the build regenerates it when the inputs or the generator change.\n"
     << "// inputs hash (FNV-1a 64 of inputs file + generator version): " << hash_text << "\n"
     << "#pragma once\n#include <cstdint>\n\nnamespace needle::mpc::generated {\n\n"
     << "inline constexpr std::uint64_t kInputsHash = 0x" << hash_text << "ULL;\n"
     << "inline constexpr int kHorizon = " << c.n << ";\n"
     << "inline constexpr int kJoints = " << kJoints << ";\n"
     << "inline constexpr double kSamplePeriod_s = " << fmt(in.sample_period_s) << ";\n"
     << "inline constexpr double kStageWeightQ = " << fmt(in.q_weight) << ";\n"
     << "inline constexpr double kStageWeightQd = " << fmt(in.qd_weight) << ";\n"
     << "inline constexpr double kInputWeight = " << fmt(in.input_weight) << ";\n"
     << "inline constexpr int kMaxNewtonIterations = " << in.max_newton_iterations << ";\n"
     << "inline constexpr int kMaxOuterIterations = " << in.max_outer_iterations << ";\n"
     << "inline constexpr double kPrimalTolerance = " << fmt(in.primal_tolerance)
     << ";  // rad, rad/s\n"
     << "inline constexpr double kStationarityTolerance = " << fmt(in.stationarity_tolerance)
     << ";  // relative to max(1, |f|_inf)\n"
     << "inline constexpr double kHessianLipschitz = " << fmt(c.lipschitz) << ";\n"
     << "inline constexpr double kHessianStrongConvexity = " << fmt(c.strong_convexity) << ";\n"
     << "inline constexpr double kCertifiedRelativeSuboptimality = "
     << fmt(in.certified_relative_suboptimality)
     << ";  // run-time certificate: V - V* <= rel V* + abs\n"
     << "inline constexpr double kCertifiedAbsoluteSuboptimality = "
     << fmt(in.certified_absolute_suboptimality) << ";\n"
     << "inline constexpr double kFgmMomentum = " << fmt(c.fgm_momentum) << ";\n"
     << "inline constexpr double kFgmSuboptimality = " << fmt(in.fgm_suboptimality)
     << ";  // a-priori FGM certificate: V - V*_box <= this (absolute)\n";
  int fgm_max = 0;
  os << "// gradient steps of the FGM certifying kFgmSuboptimality from any start in joint j's "
        "box\n"
     << "inline constexpr int kFgmCertifiedIterations[" << kJoints << "] = {";
  for (int j = 0; j < kJoints; ++j) {
    const int k = c.fgm_certified_iterations[static_cast<std::size_t>(j)];
    fgm_max = std::max(fgm_max, k);
    os << (j ? ", " : "") << k;
  }
  os << "};\n"
     << "inline constexpr int kFgmCertifiedIterationsMax = " << fgm_max << ";\n\n";
  Eigen::MatrixXd q_max(1, kJoints), qd_max(1, kJoints), qdd_max(1, kJoints);
  for (int j = 0; j < kJoints; ++j) {
    q_max(0, j) = in.q_max_rad[static_cast<std::size_t>(j)];
    qd_max(0, j) = in.qd_max_rad_per_s[static_cast<std::size_t>(j)];
    qdd_max(0, j) = in.qdd_max_rad_per_s2[static_cast<std::size_t>(j)];
  }
  emit_array(os, "kPositionLimit_rad", q_max, "|q| limits per joint, margin applied");
  emit_array(os, "kVelocityLimit_rad_per_s", qd_max, "|qd| limits per joint, margin applied");
  emit_array(os, "kAccelerationLimit_rad_per_s2", qdd_max, "|u| limits per joint, margin applied");
  emit_array(os, "kWeightQ", c.weight_q.transpose(), "weights of q_1..q_N (Q, Qf at N)");
  emit_array(os, "kWeightQd", c.weight_qd.transpose(), "weights of qd_1..qd_N (Q, Qf at N)");
  emit_array(os, "kGammaQ", c.gamma_q, "row-major N x N: q_{k+1} depends on u_0..u_k");
  emit_array(os, "kGammaV", c.gamma_v, "row-major N x N: qd_{k+1} depends on u_0..u_k");
  emit_array(os, "kHessian", c.hessian, "row-major N x N condensed Hessian H");
  emit_array(os, "kHessianInverse", c.hessian_inverse,
             "row-major N x N, H^-1 (unconstrained optimum)");
  os << "inline constexpr int kBrakingRows = " << c.braking_lookahead_s.size() << ";\n";
  emit_array(
      os, "kBrakingLookahead_s", c.braking_lookahead_s.transpose(),
      "terminal braking rows |q_N + c_e qd_N| <= q_max_j + d_je: c_e, the same for every joint");
  emit_array(os, "kBrakingOffset_rad", c.braking_offset_rad,
             "row-major kJoints x kBrakingRows: d_je");
  emit_array(
      os, "kPenalty", c.penalty.transpose(),
      "augmented-Lagrangian penalty per state row (q_1, qd_1, ..., q_N, qd_N, braking rows)");
  os << "}  // namespace needle::mpc::generated\n";
  return os.str();
}

}  // namespace needle::codegen::mpc
