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
    for (int i = 0; i < n_; ++i) {
      for (int j = 0; j <= i; ++j) gram_(i, j) = decay * gram_(i, j) + x(i) * x(j);
      cross_.row(i) = decay * cross_.row(i) + x(i) * z.transpose();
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
    // Lower Cholesky factor of G + ridge I, row by row (rows are contiguous: every inner
    // product runs along two rows).
    for (int i = 0; i < n_; ++i) {
      for (int j = 0; j <= i; ++j) {
        double s = gram_(i, j) + (i == j ? ridge : 0.0);
        for (int k = 0; k < j; ++k) s -= factor_(i, k) * factor_(j, k);
        if (i == j) {
          if (!(s > 0.0)) return false;
          factor_(i, i) = std::sqrt(s);
        } else {
          factor_(i, j) = s / factor_(j, j);
        }
      }
    }
    // L Y = B, then L^T C = Y, all targets at once: each step scales and subtracts whole rows
    // of the targets (contiguous, kTargets long), one factor entry per row operation.
    scratch_ = cross_;
    for (int i = 0; i < n_; ++i) {
      for (int k = 0; k < i; ++k) scratch_.row(i) -= factor_(i, k) * scratch_.row(k);
      scratch_.row(i) /= factor_(i, i);
    }
    for (int i = n_ - 1; i >= 0; --i) {
      for (int k = i + 1; k < n_; ++k) scratch_.row(i) -= factor_(k, i) * scratch_.row(k);
      scratch_.row(i) /= factor_(i, i);
    }
    if (!scratch_.topRows(n_).allFinite()) return false;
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
  // Row-major: the Cholesky's inner products and the solves' row operations run along rows.
  using Square = Eigen::Matrix<double, kMaxInputs, kMaxInputs, Eigen::RowMajor>;
  using Columns = Eigen::Matrix<double, kMaxInputs, kTargets,
                                kTargets == 1 ? Eigen::ColMajor : Eigen::RowMajor>;
  int n_ = 1;
  long rows_ = 0;
  bool fitted_ = false;
  Square gram_ = Square::Zero();  // lower triangle used
  Square factor_ = Square::Zero();
  Columns cross_ = Columns::Zero();
  Columns coefficients_ = Columns::Zero();
  Columns scratch_ = Columns::Zero();
};

}  // namespace needle::gp
