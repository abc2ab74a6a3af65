#include "tests/mpc/dense_qp_reference.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace needle::mpc::test {

DenseQp build_dense_qp(const TrackingWeights& w, double q0, double qd0,
                       const Eigen::VectorXd& q_ref, const Eigen::VectorXd& qd_ref,
                       const Eigen::VectorXd& u_ref, const JointLimits& limits) {
  const int n = w.horizon;
  const double ts = w.sample_period_s;
  Eigen::Matrix2d a;
  a << 1.0, ts, 0.0, 1.0;
  const Eigen::Vector2d b(0.5 * ts * ts, ts);
  // x_k = free_k + sens_k U, propagated with A and B.
  Eigen::Vector2d free(q0, qd0);
  Eigen::MatrixXd sens = Eigen::MatrixXd::Zero(2, n);
  DenseQp qp;
  qp.hessian = Eigen::MatrixXd::Zero(n, n);
  qp.linear = Eigen::VectorXd::Zero(n);
  qp.constant = 0.0;
  const int nb = static_cast<int>(limits.braking_lookahead_s.size());
  qp.constraint_matrix = Eigen::MatrixXd::Zero(2 * n + 4 * n + 2 * nb, n);
  qp.constraint_bound = Eigen::VectorXd::Zero(2 * n + 4 * n + 2 * nb);
  for (int k = 0; k < n; ++k) {
    qp.constraint_matrix(2 * k, k) = 1.0;
    qp.constraint_matrix(2 * k + 1, k) = -1.0;
    qp.constraint_bound(2 * k) = limits.input_limit;
    qp.constraint_bound(2 * k + 1) = limits.input_limit;
  }
  auto add_state_cost = [&](int k, double wq, double wqd) {
    const Eigen::Vector2d e = free - Eigen::Vector2d(q_ref(k), qd_ref(k));
    const Eigen::Matrix2d weight = Eigen::Vector2d(wq, wqd).asDiagonal();
    // (free + S U - r)' W (free + S U - r) = U' S'WS U + 2 e'WS U + e'We
    qp.hessian += 2.0 * sens.transpose() * weight * sens;
    qp.linear += 2.0 * sens.transpose() * weight * e;
    qp.constant += e.dot(weight * e);
  };
  for (int k = 0; k < n; ++k) {
    add_state_cost(k, w.q, w.qd);
    // Input cost r (u_k - ur_k)^2.
    qp.hessian(k, k) += 2.0 * w.r;
    qp.linear(k) += -2.0 * w.r * u_ref(k);
    qp.constant += w.r * u_ref(k) * u_ref(k);
    // Propagate to k + 1.
    free = a * free;
    sens = (a * sens).eval();
    sens.col(k) += b;
    const int row = 2 * n + 4 * k;
    qp.constraint_matrix.row(row) = sens.row(0);
    qp.constraint_bound(row) = limits.position_limit_rad(k) - free(0);
    qp.constraint_matrix.row(row + 1) = -sens.row(0);
    qp.constraint_bound(row + 1) = limits.position_limit_rad(k) + free(0);
    qp.constraint_matrix.row(row + 2) = sens.row(1);
    qp.constraint_bound(row + 2) = limits.velocity_limit_rad_per_s(k) - free(1);
    qp.constraint_matrix.row(row + 3) = -sens.row(1);
    qp.constraint_bound(row + 3) = limits.velocity_limit_rad_per_s(k) + free(1);
  }
  for (int e = 0; e < nb; ++e) {  // free and sens are x_N's now
    const double c = limits.braking_lookahead_s(e);
    const int row = 6 * n + 2 * e;
    qp.constraint_matrix.row(row) = sens.row(0) + c * sens.row(1);
    qp.constraint_bound(row) = limits.braking_limit_rad(e) - (free(0) + c * free(1));
    qp.constraint_matrix.row(row + 1) = -(sens.row(0) + c * sens.row(1));
    qp.constraint_bound(row + 1) = limits.braking_limit_rad(e) + (free(0) + c * free(1));
  }
  add_state_cost(n, w.q_terminal, w.qd_terminal);
  // e'We with e = e0 + S U is U'S'WSU + 2 e0'WS U + e0'We0 = 0.5 U'HU + f'U + c as summed above.
  qp.hessian = 0.5 * (qp.hessian + qp.hessian.transpose()).eval();
  return qp;
}

namespace {

// The minimiser with the active rows as equalities and its multipliers, solved afresh from the
// full KKT system so that round-off of the incremental steps does not accumulate.
void resolve_on_active_set(const Eigen::MatrixXd& hessian, const Eigen::VectorXd& linear,
                           const Eigen::MatrixXd& g, const Eigen::VectorXd& h,
                           const std::vector<int>& active, Eigen::VectorXd& u,
                           std::vector<double>& lambda) {
  const int n = static_cast<int>(hessian.rows());
  const int q = static_cast<int>(active.size());
  Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(n + q, n + q);
  Eigen::VectorXd rhs(n + q);
  kkt.topLeftCorner(n, n) = hessian;
  rhs.head(n) = -linear;
  for (int j = 0; j < q; ++j) {
    const int i = active[static_cast<std::size_t>(j)];
    kkt.block(0, n + j, n, 1) = g.row(i).transpose();
    kkt.block(n + j, 0, 1, n) = g.row(i);
    rhs(n + j) = h(i);
  }
  Eigen::VectorXd solution = kkt.partialPivLu().solve(rhs);
  if (!solution.allFinite()) solution = kkt.fullPivLu().solve(rhs);  // (nearly) dependent rows
  u = solution.head(n);
  for (int j = 0; j < q; ++j) lambda[static_cast<std::size_t>(j)] = std::max(0.0, solution(n + j));
}

}  // namespace

DenseQpSolution solve_dense_qp(const DenseQp& qp) {
  const int n = static_cast<int>(qp.hessian.rows());
  const int m = static_cast<int>(qp.constraint_matrix.rows());
  DenseQpSolution out;
  const Eigen::LLT<Eigen::MatrixXd> llt(qp.hessian);
  if (llt.info() != Eigen::Success) return out;
  const Eigen::MatrixXd h_inverse = llt.solve(Eigen::MatrixXd::Identity(n, n));
  // Constraints as c_i(U) = h_i - G_i U >= 0, each row scaled to unit norm (the rows' scales
  // differ by 1e4: inputs vs positions) so that one tolerance fits all.
  Eigen::MatrixXd g = qp.constraint_matrix;
  Eigen::VectorXd h = qp.constraint_bound;
  for (int i = 0; i < m; ++i) {
    const double norm = g.row(i).norm();
    g.row(i) /= norm;
    h(i) /= norm;
  }
  constexpr double kFeasibilityTolerance = 1e-10;  // in units of U (rad/s^2)
  Eigen::VectorXd u = -h_inverse * qp.linear;
  std::vector<int> active;
  std::vector<double> lambda;
  const int max_iterations = 50 * (n + m);
  int iteration = 0;
  bool done = false;
  while (!done && iteration < max_iterations) {
    ++iteration;
    // Step 1: the most violated constraint.
    const Eigen::VectorXd slack = h - g * u;
    int p = -1;
    double worst = -kFeasibilityTolerance;
    for (int i = 0; i < m; ++i) {
      if (std::find(active.begin(), active.end(), i) != active.end()) continue;
      if (slack(i) < worst) {
        worst = slack(i);
        p = i;
      }
    }
    if (p < 0) {
      done = true;
      break;
    }
    double lambda_p = 0.0;
    // Step 2: move towards satisfying p while keeping the active set at equality.
    for (int inner = 0; inner <= m + 1; ++inner) {
      const int q = static_cast<int>(active.size());
      const Eigen::VectorXd np = -g.row(p).transpose();  // normal of c_p >= 0
      Eigen::MatrixXd normals(n, q);
      for (int j = 0; j < q; ++j)
        normals.col(j) = -g.row(active[static_cast<std::size_t>(j)]).transpose();
      Eigen::VectorXd r = Eigen::VectorXd::Zero(q);
      if (q > 0) {
        const Eigen::MatrixXd m_aa = normals.transpose() * h_inverse * normals;
        r = m_aa.ldlt().solve(normals.transpose() * h_inverse * np);
      }
      const Eigen::VectorXd z = h_inverse * (np - normals * r);
      double t1 = std::numeric_limits<double>::infinity();
      int drop = -1;
      for (int j = 0; j < q; ++j) {
        if (r(j) > 1e-14) {
          const double ratio = lambda[static_cast<std::size_t>(j)] / r(j);
          if (ratio < t1) {
            t1 = ratio;
            drop = j;
          }
        }
      }
      const double zn = z.dot(np);
      const double s_p = h(p) - g.row(p).dot(u);
      const bool dependent = zn <= 1e-12 * np.dot(h_inverse * np);
      const double t2 = dependent ? std::numeric_limits<double>::infinity() : -s_p / zn;
      const double t = std::min(t1, t2);
      if (!std::isfinite(t)) {
        // No step can reduce the violation: infeasible, unless the violation is round-off at a
        // degenerate vertex (the softened problems' braking trajectory is often the only
        // feasible point).
        if (s_p < -1e-8) return out;
        done = true;
        break;
      }
      if (!dependent) u += t * z;
      for (int j = 0; j < q; ++j) lambda[static_cast<std::size_t>(j)] -= t * r(j);
      lambda_p += t;
      if (!dependent && t2 <= t1) {
        active.push_back(p);
        lambda.push_back(lambda_p);
        resolve_on_active_set(qp.hessian, qp.linear, g, h, active, u, lambda);
        break;
      }
      active.erase(active.begin() + drop);
      lambda.erase(lambda.begin() + drop);
    }
  }
  if (!done || !u.allFinite()) return out;
  out.solved = true;
  out.inputs = u;
  out.objective = 0.5 * u.dot(qp.hessian * u) + qp.linear.dot(u) + qp.constant;
  out.max_violation = std::max(0.0, (qp.constraint_matrix * u - qp.constraint_bound).maxCoeff());
  Eigen::VectorXd stationarity = qp.hessian * u + qp.linear;
  out.multipliers = Eigen::VectorXd::Zero(m);
  for (std::size_t j = 0; j < active.size(); ++j) {
    stationarity += lambda[j] * g.row(active[j]).transpose();
    out.multipliers(active[j]) =
        lambda[j] / qp.constraint_matrix.row(active[j]).norm();  // unscaled rows
  }
  out.kkt_residual = stationarity.cwiseAbs().maxCoeff();
  out.iterations = iteration;
  out.active_constraints = static_cast<int>(active.size());
  return out;
}

// The README's primal tolerance: a limit is widened where the braking trajectory exceeds it by
// more.
constexpr double kPrimalTolerance = 1e-11;

JointLimits soften_for_braking(const TrackingWeights& w, double q0, double qd0,
                               const JointLimits& limits, bool& softened) {
  JointLimits out = limits;
  softened = false;
  const double ts = w.sample_period_s;
  double q = q0, qd = qd0, excursion = 0.0;
  for (int k = 0; k < w.horizon; ++k) {
    const double gain = qd * q > 0.0 ? -2.0 : -1.0;  // towards the nearer limit: hold; else stop
    const double u = std::clamp(gain * qd / ts, -limits.input_limit, limits.input_limit);
    q += ts * qd + 0.5 * ts * ts * u;
    qd += ts * u;
    excursion = std::max(excursion, std::fabs(q));
    if (excursion > out.position_limit_rad(k) + kPrimalTolerance) {
      out.position_limit_rad(k) = excursion;
      softened = true;
    }
    if (std::fabs(qd) > out.velocity_limit_rad_per_s(k) + kPrimalTolerance) {
      out.velocity_limit_rad_per_s(k) = std::fabs(qd);
      softened = true;
    }
  }
  for (Eigen::Index e = 0; e < out.braking_lookahead_s.size(); ++e) {
    const double b = std::fabs(q + out.braking_lookahead_s(e) * qd);
    if (b > out.braking_limit_rad(e) + kPrimalTolerance) {
      out.braking_limit_rad(e) = b;
      softened = true;
    }
  }
  return out;
}

void add_braking_rows(int rows, double c_max, double q_max, double qdd_max, JointLimits& limits) {
  limits.braking_lookahead_s.resize(rows);
  limits.braking_limit_rad.resize(rows);
  double offset = 0.0;
  for (int e = 0; e < rows; ++e) {
    const double c = c_max * (e + 1) / rows;
    if (e > 0)
      offset +=
          (c - limits.braking_lookahead_s(e - 1)) * qdd_max * limits.braking_lookahead_s(e - 1);
    limits.braking_lookahead_s(e) = c;
    limits.braking_limit_rad(e) = q_max + offset;
  }
}

}  // namespace needle::mpc::test
