#pragma once
// Log marginal likelihood of a centred window under the quasi-periodic kernel, and its analytic
// gradient with respect to the log hyperparameters (log c, log l, log lp, log p, log sn2):
//   LML = -1/2 y' K^-1 y - 1/2 log|K| - n/2 log 2 pi,
//   d LML / d theta_j = 1/2 tr((alpha alpha' - K^-1) dK/d theta_j),  alpha = K^-1 y.
#include <Eigen/Core>

#include "firmware/gp/quasi_periodic_kernel.hpp"

namespace needle::codegen {

using LogHyperparameters = Eigen::Matrix<double, 5, 1>;

LogHyperparameters to_log(const gp::QuasiPeriodicHyperparameters& h);
gp::QuasiPeriodicHyperparameters from_log(const LogHyperparameters& x);

// Returns -inf if K is not positive definite. gradient may be null.
double window_log_likelihood(const Eigen::VectorXd& t_s, const Eigen::VectorXd& y_centred,
                             const gp::QuasiPeriodicHyperparameters& h,
                             LogHyperparameters* gradient);

}  // namespace needle::codegen
