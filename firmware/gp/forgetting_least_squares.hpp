#pragma once
// Linear least squares with exponential forgetting, several targets sharing one regressor:
//   G = sum_r d_r x_r x_r^T,  B = sum_r d_r x_r z_r^T,  coefficients C = (G + ridge I)^-1 B,
// d_r the product of the decays applied since row r was added. add() is O(n^2) (one rank-1 update
// of G), refit() O(n^3 / 6 + n^2 T) (Cholesky, then two triangular solves per target), predict()
// O(n T). Fixed storage for kMaxInputs x kMaxInputs; n is chosen at reset() (<= kMaxInputs).
// Why forgetting and not a sliding window: removing old rows would need their regressors, i.e. a
// history longer than anything else here keeps; forgetting needs none.
#include <Eigen/Core>
#include <cmath>

namespace needle::gp {

template <int kMaxInputs, int kTargets>
class ForgettingLeastSquares {
 public:
  using Inputs = Eigen::Matrix<double, kMaxInputs, 1>;  // entries >= inputs() ignored
  using Targets = Eigen::Matrix<double, kTargets, 1>;

  void reset(int inputs) {
    n_ = inputs < 1 ? 1 : (inputs > kMaxInputs ? kMaxInputs : inputs);
    gram_.setZero();
    cross_.setZero();
    coefficients_.setZero();
    rows_ = 0;
    fitted_ = false;
  }
  int inputs() const { return n_; }
  long rows() const { return rows_; }  // rows added since reset() (not weighted)
  bool fitted() const { return fitted_; }

  // Scales what was added before by `decay` (in (0, 1]), then adds the row (x, z).
  void add(const Inputs& x, const Targets& z, double decay) {
    for (int j = 0; j < n_; ++j) {
      for (int i = j; i < n_; ++i) gram_(i, j) = decay * gram_(i, j) + x(i) * x(j);
      cross_.row(j) = decay * cross_.row(j) + x(j) * z.transpose();
    }
    ++rows_;
  }

  // Solves for the coefficients (ridge: `relative_ridge` times the mean diagonal of G). False,
  // and the previous coefficients kept, if G is not positive definite or not finite.
  bool refit(double relative_ridge) {
    double trace = 0.0;
    for (int i = 0; i < n_; ++i) trace += gram_(i, i);
    const double ridge = relative_ridge * trace / n_;
    if (!(trace > 0.0) || !std::isfinite(trace)) return false;
    for (int j = 0; j < n_; ++j) {  // lower Cholesky factor of G + ridge I, column by column
      double d = gram_(j, j) + ridge;
      for (int k = 0; k < j; ++k) d -= factor_(j, k) * factor_(j, k);
      if (!(d > 0.0)) return false;
      factor_(j, j) = std::sqrt(d);
      for (int i = j + 1; i < n_; ++i) {
        double s = gram_(i, j);
        for (int k = 0; k < j; ++k) s -= factor_(i, k) * factor_(j, k);
        factor_(i, j) = s / factor_(j, j);
      }
    }
    for (int t = 0; t < kTargets; ++t) {
      for (int i = 0; i < n_; ++i) {  // L y = b
        double s = cross_(i, t);
        for (int k = 0; k < i; ++k) s -= factor_(i, k) * solution_(k);
        solution_(i) = s / factor_(i, i);
      }
      for (int i = n_ - 1; i >= 0; --i) {  // L^T c = y
        double s = solution_(i);
        for (int k = i + 1; k < n_; ++k) s -= factor_(k, i) * solution_(k);
        solution_(i) = s / factor_(i, i);
      }
      if (!solution_.head(n_).allFinite()) return false;
      scratch_.col(t) = solution_;
    }
    coefficients_ = scratch_;
    fitted_ = true;
    return true;
  }

  // C^T x (zero until the first successful refit()).
  Targets predict(const Inputs& x) const {
    Targets out = Targets::Zero();
    for (int i = 0; i < n_; ++i) out += coefficients_.row(i).transpose() * x(i);
    return out;
  }

 private:
  using Square = Eigen::Matrix<double, kMaxInputs, kMaxInputs>;
  using Columns = Eigen::Matrix<double, kMaxInputs, kTargets>;
  int n_ = 1;
  long rows_ = 0;
  bool fitted_ = false;
  Square gram_ = Square::Zero();  // lower triangle used
  Square factor_ = Square::Zero();
  Columns cross_ = Columns::Zero();
  Columns coefficients_ = Columns::Zero();
  Columns scratch_ = Columns::Zero();
  Inputs solution_ = Inputs::Zero();
};

}  // namespace needle::gp
