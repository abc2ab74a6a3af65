#include "firmware/gp/sliding_cholesky.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace needle::gp {
namespace {
using ConstMap = Eigen::Map<const Eigen::VectorXd>;
using Map = Eigen::Map<Eigen::VectorXd>;
}  // namespace

void SlidingCholesky::forward_solve(const double* b, double* x) const {
  for (int i = 0; i < size_; ++i) {
    const double* li = row(i);
    // Row i is contiguous: a vectorised dot product with the solved part.
    const double dot = i == 0 ? 0.0 : ConstMap(li, i).dot(ConstMap(x, i));
    x[i] = (b[i] - dot) / li[i];
  }
}

void SlidingCholesky::backward_solve(double* x) const {
  // L^T x = b by columns of L^T = rows of L, so every access is contiguous (axpy form).
  for (int i = size_ - 1; i >= 0; --i) {
    const double* li = row(i);
    x[i] /= li[i];
    if (i > 0) Map(x, i) -= x[i] * ConstMap(li, i);
  }
}

bool SlidingCholesky::append_row(const double* off_diagonal, double diagonal) {
  if (size_ >= kCapacity || !(diagonal > 0.0) || !std::isfinite(diagonal)) return false;
  double* target = packed_ + row_start(size_);
  std::copy(off_diagonal, off_diagonal + size_, target);
  target[size_] = diagonal;
  ++size_;
  return true;
}

void SlidingCholesky::pop_newest() {
  if (size_ > 0) --size_;
}

void SlidingCholesky::drop_oldest() {
  const int n = size_;
  if (n <= 1) {
    size_ = 0;
    return;
  }
  // L = [l00 0; l1 L22]: K22 = L22 L22' + l1 l1'. Rotate l1 into L22 column by column.
  double* x = rotation_work_;
  for (int i = 1; i < n; ++i) x[i] = packed_[row_start(i)];
  for (int k = 1; k < n; ++k) {
    double* diag = packed_ + row_start(k) + k;
    const double r = std::sqrt(*diag * *diag + x[k] * x[k]);
    const double c = *diag / r;
    const double s = x[k] / r;
    *diag = r;
    // Column k below the diagonal: rows i > k, element (i, k); rows are i+1 apart in memory.
    double* lik = diag + (k + 1);
    for (int i = k + 1; i < n; ++i) {
      const double l = *lik;
      *lik = c * l + s * x[i];
      x[i] = c * x[i] - s * l;
      lik += i + 1;
    }
  }
  // Move rows up: new row i-1 = old row i without its column 0. Destinations lie before
  // sources, so a forward copy is safe.
  for (int i = 1; i < n; ++i) {
    const double* source = packed_ + row_start(i) + 1;
    std::copy(source, source + i, packed_ + row_start(i - 1));
  }
  size_ = n - 1;
}

double SlidingCholesky::half_log_determinant() const {
  double sum = 0.0;
  for (int i = 0; i < size_; ++i) sum += std::log(packed_[row_start(i) + i]);
  return sum;
}

}  // namespace needle::gp
