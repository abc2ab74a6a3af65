#include "firmware/gp/sliding_cholesky.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace needle::gp {
namespace {
using ConstMap = Eigen::Map<const Eigen::VectorXd>;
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
  // L^T x = b by columns of L^T = rows of L, so every access is contiguous (axpy form). Rows
  // are taken four at a time: their small triangle first, then one pass subtracts all four
  // from the entries below, loading and storing each entry of x once instead of four times.
  // The subtractions keep the one-row order, so the result is the same to the bit.
  int i = size_ - 1;
  for (; i >= 4; i -= 4) {
    const double* r0 = row(i);
    const double* r1 = row(i - 1);
    const double* r2 = row(i - 2);
    const double* r3 = row(i - 3);
    const double x0 = x[i] / r0[i];
    const double x1 = (x[i - 1] - x0 * r0[i - 1]) / r1[i - 1];
    const double x2 = (x[i - 2] - x0 * r0[i - 2] - x1 * r1[i - 2]) / r2[i - 2];
    const double x3 = (x[i - 3] - x0 * r0[i - 3] - x1 * r1[i - 3] - x2 * r2[i - 3]) / r3[i - 3];
    x[i] = x0;
    x[i - 1] = x1;
    x[i - 2] = x2;
    x[i - 3] = x3;
    for (int k = 0; k < i - 3; ++k) x[k] = x[k] - x0 * r0[k] - x1 * r1[k] - x2 * r2[k] - x3 * r3[k];
  }
  for (; i >= 0; --i) {
    const double* li = row(i);
    x[i] /= li[i];
    for (int k = 0; k < i; ++k) x[k] -= x[i] * li[k];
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
  //
  // Speed: each row's carry x is a serial chain (x = c x - s l), latency-bound. Rows are taken
  // kBlock at a time: the rotations they all share (k < first row of the block) run over the
  // block's rows together, so kBlock independent chains interleave; the small triangle of
  // rotations defined inside the block follows row by row. Reads of iteration k (column k of
  // the block's rows) never hit what iteration k writes (column k-1 of the rows one up).
  constexpr int kBlock = 4;
  double* c = rotation_cos_;
  double* s = rotation_sin_;
  int i = 1;
  for (; i + kBlock <= n; i += kBlock) {
    const double* src[kBlock];
    double* dst[kBlock];
    double x[kBlock];
    for (int r = 0; r < kBlock; ++r) {
      src[r] = packed_ + row_start(i + r);
      dst[r] = packed_ + row_start(i + r - 1);
      x[r] = src[r][0];
    }
    for (int k = 1; k < i; ++k) {
      const double ck = c[k], sk = s[k];
      double l[kBlock];
      for (int r = 0; r < kBlock; ++r) l[r] = src[r][k];
      for (int r = 0; r < kBlock; ++r) {
        dst[r][k - 1] = ck * l[r] + sk * x[r];
        x[r] = ck * x[r] - sk * l[r];
      }
    }
    // Inside the block: row r meets the rotations of rows i..i+r-1, then defines its own.
    for (int r = 0; r < kBlock; ++r) {
      for (int k = i; k < i + r; ++k) {
        const double l = src[r][k];
        dst[r][k - 1] = c[k] * l + s[k] * x[r];
        x[r] = c[k] * x[r] - s[k] * l;
      }
      const int row = i + r;
      const double d = src[r][row];
      const double radius = std::sqrt(d * d + x[r] * x[r]);
      c[row] = d / radius;
      s[row] = x[r] / radius;
      dst[r][row - 1] = radius;
    }
  }
  for (; i < n; ++i) {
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

void SlidingCholesky::carry_through_drop(double* v) const {
  double x = v[0];
  for (int k = 1; k <= size_; ++k) {
    const double vk = v[k];
    v[k - 1] = rotation_cos_[k] * vk + rotation_sin_[k] * x;
    x = rotation_cos_[k] * x - rotation_sin_[k] * vk;
  }
}

double SlidingCholesky::half_log_determinant() const {
  double sum = 0.0;
  for (int i = 0; i < size_; ++i) sum += std::log(packed_[row_start(i) + i]);
  return sum;
}

}  // namespace needle::gp
