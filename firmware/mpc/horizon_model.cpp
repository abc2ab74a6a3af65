#include "firmware/mpc/horizon_model.hpp"

namespace needle::mpc::detail {
namespace {
constexpr int kN = kHorizon;
constexpr double kTs = generated::kSamplePeriod_s;
constexpr double kHalfTs2 = 0.5 * kTs * kTs;
}  // namespace

void forced_rows(const HorizonInputs& u, HorizonRows& rows) {
  double q = 0.0, qd = 0.0;
  for (int k = 0; k < kN; ++k) {
    q += kTs * qd + kHalfTs2 * u(k);
    qd += kTs * u(k);
    rows(2 * k) = q;
    rows(2 * k + 1) = qd;
  }
  for (int e = 0; e < kBrakingRows; ++e)
    rows(kStageRows + e) = q + generated::kBrakingLookahead_s[e] * qd;
}

void adjoint_rows(const HorizonRows& a, HorizonInputs& g) {
  // The braking rows b_e = q_N + c_e qd_N fold into the last stage's weights.
  double last_q = a(kStageRows - 2), last_qd = a(kStageRows - 1);
  for (int e = 0; e < kBrakingRows; ++e) {
    last_q += a(kStageRows + e);
    last_qd += generated::kBrakingLookahead_s[e] * a(kStageRows + e);
  }
  double sum_q = 0.0, moment_q = 0.0, sum_qd = 0.0;
  for (int i = kN - 1; i >= 0; --i) {
    moment_q += sum_q;  // sum_{k>i} a_q(k) (k - i)
    sum_q += i == kN - 1 ? last_q : a(2 * i);
    sum_qd += i == kN - 1 ? last_qd : a(2 * i + 1);
    g(i) = kTs * kTs * (moment_q + 0.5 * sum_q) + kTs * sum_qd;
  }
}

void objective_gradient(const JointProblem& p, const HorizonInputs& u, HorizonRows& rows,
                        HorizonInputs& g) {
  forced_rows(u, rows);
  rows += p.free_response;
  HorizonRows a;
  for (int i = 0; i < kStateRows; ++i) a(i) = 2.0 * p.row_weight(i) * (rows(i) - p.reference(i));
  adjoint_rows(a, g);
  for (int k = 0; k < kN; ++k)
    g(k) += 2.0 * generated::kInputWeight * (u(k) - p.input_reference(k));
}

void linear_term(const JointProblem& p, HorizonInputs& f) {
  HorizonRows a;
  for (int i = 0; i < kStateRows; ++i)
    a(i) = 2.0 * p.row_weight(i) * (p.free_response(i) - p.reference(i));
  adjoint_rows(a, f);
  for (int k = 0; k < kN; ++k) f(k) += 2.0 * generated::kInputWeight * (0.0 - p.input_reference(k));
}

double objective_value(const JointProblem& p, const HorizonInputs& u, const HorizonRows& rows) {
  double v = p.constant;
  for (int i = 0; i < kStateRows; ++i)
    v += p.row_weight(i) * (rows(i) - p.reference(i)) * (rows(i) - p.reference(i));
  for (int k = 0; k < kN; ++k)
    v += generated::kInputWeight * (u(k) - p.input_reference(k)) * (u(k) - p.input_reference(k));
  return v;
}

}  // namespace needle::mpc::detail
