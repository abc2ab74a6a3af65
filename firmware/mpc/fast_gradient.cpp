#include "firmware/mpc/fast_gradient.hpp"

#include <cmath>

#include "firmware/mpc/horizon_model.hpp"

namespace needle::mpc {
namespace {

void project(HorizonInputs& u, double a) { u = u.cwiseMax(-a).cwiseMin(a); }

}  // namespace

void solve_box_qp_fgm(const JointProblem& p, const HorizonInputs& start, int iterations, FgmResult& out,
                      double* trace_objective) {
  const double a = p.input_limit;
  const double step = 1.0 / generated::kHessianLipschitz;
  const double momentum = generated::kFgmMomentum;  // (sqrt L - sqrt mu) / (sqrt L + sqrt mu)
  HorizonRows rows;
  HorizonInputs g;
  // The first projected gradient step from z bounds the initial term of the certificate.
  HorizonInputs z = start;
  project(z, a);
  detail::objective_gradient(p, z, rows, g);
  HorizonInputs u = z - step * g;
  project(u, a);
  if (trace_objective != nullptr) trace_objective[0] = joint_objective(p, u);
  HorizonInputs u_previous = u, extrapolated = u;
  for (int k = 1; k < iterations; ++k) {
    detail::objective_gradient(p, extrapolated, rows, g);
    u_previous = u;
    u = extrapolated - step * g;
    project(u, a);
    extrapolated = u + momentum * (u - u_previous);
    if (trace_objective != nullptr) trace_objective[k] = joint_objective(p, u);
  }
  out.inputs = u;
  out.objective = joint_objective(p, u);
  out.iterations = iterations < 1 ? 1 : iterations;
}

}  // namespace needle::mpc
