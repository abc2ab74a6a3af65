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
  // L = [l00 0; l1 L22]: K22 = L22 L22' + l1 l1'. Givens rotations k = 1..n-1 fold l1 into L22.
  // Row by row: row i meets rotations 1..i-1 in order, carrying its entry of l1, then defines
  // rotation i at its diagonal. Every access is along a contiguous row (the column-by-column
  // order strides through the packed rows), and each finished row is written one row up
  // without its column 0: the destination ends where row i begins, so nothing unread is hit.
  double* c = rotation_cos_;
  double* s = rotation_sin_;
  for (int i = 1; i < n; ++i) {
    const double* source = packed_ + row_start(i);
    double* target = packed_ + row_start(i - 1);
    double x = source[0];
    for (int k = 1; k < i; ++k) {
      const double l = source[k];
      target[k - 1] = c[k] * l + s[k] * x;
      x = c[k] * x - s[k] * l;
    }
    const double d = source[i];
    const double r = std::sqrt(d * d + x * x);
    c[i] = d / r;
    s[i] = x / r;
    target[i - 1] = r;
  }
  size_ = n - 1;
}

double SlidingCholesky::half_log_determinant() const {
  double sum = 0.0;
  for (int i = 0; i < size_; ++i) sum += std::log(packed_[row_start(i) + i]);
  return sum;
}

}  // namespace needle::gp
