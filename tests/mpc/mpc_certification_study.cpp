// What an a-priori certified iteration count would cost for the full problem (input box AND state
// rows), measured on the oracle's closed loops (not a test; run by hand, figures in
// firmware/mpc/README.md, "Why no a-priori count for the state rows").
//
// Every first-order method with an a-priori count on problems with general rows (dual or
// augmented-Lagrangian gradient methods: Richter et al. 2013, Patrinos & Bemporad 2014, Nedelcu,
// Necoara & Tran-Dinh 2014) states it through a bound R >= |w*| on the optimal multipliers over
// the admissible states and references. The count a certificate would have to state is therefore
// at least the count implied by the multipliers of the instances actually met. For each joint
// solve of the oracle's three scenarios (warm-started closed loop over the stored steps, as the
// firmware runs it) this prints that per-instance count for
//  (B) the accelerated dual projected gradient method (GPAD) with all 90 rows dualised (inputs and
//      state rows, inner problem unconstrained and closed-form): after k steps the averaged primal
//      iterate has V - V* <= 2 L_B |w*|^2 / (k+1)^2 and row violation <= 8 L_B |w*| / (k+1)^2,
//      L_B = lambda_max(A H^-1 A'), A = [I; S] (Patrinos & Bemporad 2014, Theorem 1, y_0 = 0);
//  (A) the same with only the 60 state rows dualised and the input box kept in the inner problem,
//      L_A = lambda_max(S H^-1 S') <= |S|^2 / mu (each of its steps is a box QP of its own, which
//      the FGM certifies in kFgmCertifiedIterations gradient steps).
// Tolerances as the firmware certifies: V - V* <= 1e-7 V* + 1e-12 and rows within 1e-11.
#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "firmware/mpc/horizon_model.hpp"
#include "firmware/mpc/tracking_mpc.hpp"
#include "tests/mpc/mpc_oracle_data.hpp"

namespace {

using namespace needle::mpc;
using needle::kJoints;
using Matrix = Eigen::MatrixXd;

Matrix row_sensitivity() {  // S (60 x 30): column k = rows of a unit input at stage k
  Matrix s(kStateRows, kHorizon);
  for (int k = 0; k < kHorizon; ++k) {
    HorizonInputs u = HorizonInputs::Zero();
    u(k) = 1.0;
    HorizonRows rows;
    detail::forced_rows(u, rows);
    s.col(k) = rows;
  }
  return s;
}

double largest_eigenvalue(const Matrix& m) {
  return Eigen::SelfAdjointEigenSolver<Matrix>(m, Eigen::EigenvaluesOnly).eigenvalues().maxCoeff();
}

struct Worst {
  double value = 0.0;
  const char* scenario = "";
  int step = 0, joint = 0;
  void offer(double v, const char* sc, int k, int j) {
    if (v > value) *this = Worst{v, sc, k, j};
  }
};

}  // namespace

int main() {
  const Eigen::Map<const Eigen::Matrix<double, kHorizon, kHorizon, Eigen::RowMajor>> hessian(
      generated::kHessian);
  const Matrix h_inv = Matrix(hessian).inverse();
  const Matrix s = row_sensitivity();
  Matrix a(kHorizon + kStateRows, kHorizon);
  a << Matrix::Identity(kHorizon, kHorizon), s;
  const double l_rows = largest_eigenvalue(s * h_inv * s.transpose());
  const double l_all = largest_eigenvalue(a * h_inv * a.transpose());
  std::printf("L_A = lambda_max(S H^-1 S') = %.4g   (|S|^2/mu = %.4g)\n", l_rows,
              largest_eigenvalue(s.transpose() * s) / generated::kHessianStrongConvexity);
  std::printf("L_B = lambda_max(A H^-1 A') = %.4g\n", l_all);

  const needle::mpc::test::OracleData& data = needle::mpc::test::oracle();
  Worst step_b_objective, breathing_b_objective, norm_rows, norm_all, count_b_objective,
      count_b_rows, count_a_objective;
  long solves = 0, constrained = 0;
  for (const needle::mpc::test::OracleScenario& sc : data.scenarios) {
    TrackingMpc mpc;
    for (const needle::mpc::test::OracleStep& st : sc.steps) {
      mpc.step(st.x, st.xr, st.ur);
      for (int j = 0; j < kJoints; ++j) {
        const JointSolution& sol = mpc.last_solution(j);
        const JointProblem p = build_joint_problem(j, st.x(j), st.x(kJoints + j), st.xr.col(j),
                                                   st.xr.col(kJoints + j), st.ur.col(j));
        // The smallest multipliers any KKT point can have: grad V(U) + A_act' w = 0 over the
        // constraints active at U (within 1e-9), signs not imposed: min |w| of that affine set
        // (pseudo-inverse) is a lower bound on the norm of every valid multiplier vector.
        HorizonRows rows;
        HorizonInputs grad;
        detail::objective_gradient(p, sol.inputs, rows, grad);
        Matrix active(kHorizon, kHorizon + kStateRows);
        int n_active = 0, n_rows_active = 0;
        for (int k = 0; k < kHorizon; ++k)
          if (std::fabs(sol.inputs(k)) >= p.input_limit - 1e-9)
            active.col(n_active++) = a.row(k).transpose();
        for (int i = 0; i < kStateRows; ++i)
          if (std::fabs(rows(i)) >= p.row_limit(i) - 1e-9) {
            active.col(n_active++) = s.row(i).transpose();
            ++n_rows_active;
          }
        ++solves;
        if (n_active == 0) continue;
        ++constrained;
        const Eigen::VectorXd w =
            active.leftCols(n_active).completeOrthogonalDecomposition().solve(-grad);
        const double w_norm = w.norm();
        const double y_norm = w.tail(n_rows_active).norm();
        const double eps = generated::kCertifiedRelativeSuboptimality * std::fabs(sol.objective) +
                           generated::kCertifiedAbsoluteSuboptimality;
        const double delta = generated::kPrimalTolerance;
        norm_rows.offer(y_norm, sc.name.c_str(), st.k, j);
        norm_all.offer(w_norm, sc.name.c_str(), st.k, j);
        const double b_objective = std::sqrt(2.0 * l_all / eps) * w_norm - 1.0;
        count_b_objective.offer(b_objective, sc.name.c_str(), st.k, j);
        if (sc.name == "S1_step") step_b_objective.offer(b_objective, sc.name.c_str(), st.k, j);
        if (sc.name == "S2_breathing")
          breathing_b_objective.offer(b_objective, sc.name.c_str(), st.k, j);
        count_b_rows.offer(std::sqrt(8.0 * l_all * w_norm / delta) - 1.0, sc.name.c_str(), st.k, j);
        count_a_objective.offer(std::sqrt(2.0 * l_rows / eps) * y_norm - 1.0, sc.name.c_str(), st.k,
                                j);
      }
    }
  }
  const auto show = [](const char* what, const Worst& w) {
    std::printf("%-58s %12.4g   (%s k=%d joint %d)\n", what, w.value, w.scenario, w.step,
                w.joint + 1);
  };
  std::printf("%ld joint solves, %ld with an active constraint\n", solves, constrained);
  show("largest |y*| (state rows)", norm_rows);
  show("largest |(z*, y*)| (input bounds and state rows)", norm_all);
  show("(B) GPAD steps for V - V* <= 1e-7 V* + 1e-12", count_b_objective);
  show("(B) the same in the step scenario", step_b_objective);
  show("(B) the same in the breathing scenario", breathing_b_objective);
  show("(B) GPAD steps for row violation <= 1e-11", count_b_rows);
  show("(A) dual steps (each a box QP) for V - V* <= 1e-7 V* + 1e-12", count_a_objective);
  std::printf("FGM steps per box QP (certified, worst joint): %d\n",
              generated::kFgmCertifiedIterationsMax);
  return 0;
}
