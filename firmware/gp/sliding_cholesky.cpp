#include "firmware/gp/sliding_cholesky.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace needle::gp {
namespace {
using ConstMap = Eigen::Map<const Eigen::VectorXd>;
using Packet = Eigen::internal::packet_traits<double>::type;  // double where there is no SIMD
constexpr int kLanes = Eigen::internal::packet_traits<double>::size;

// d[r] = rows[r](0..n-1) . x(0..n-1) for kRows rows: each load of x serves all of them. The
// sums run in SIMD packets because GCC does not reassociate a scalar sum to vectorise it.
template <int kRows>
void block_dots(const double* const rows[kRows], const double* x, int n, double d[kRows]) {
  using Eigen::internal::ploadu;
  using Eigen::internal::pmadd;
  Packet s[kRows];
  for (int r = 0; r < kRows; ++r) s[r] = Eigen::internal::pset1<Packet>(0.0);
  int k = 0;
  for (; k + kLanes <= n; k += kLanes) {
    const Packet xk = ploadu<Packet>(x + k);
    for (int r = 0; r < kRows; ++r) s[r] = pmadd(ploadu<Packet>(rows[r] + k), xk, s[r]);
  }
  for (int r = 0; r < kRows; ++r) d[r] = Eigen::internal::predux(s[r]);
  for (; k < n; ++k) {
    for (int r = 0; r < kRows; ++r) d[r] += rows[r][k] * x[k];
  }
}
}  // namespace

void SlidingCholesky::forward_solve(const double* b, double* x) const {
  // Row i of L is contiguous: x_i = (b_i - L(i, 0..i-1) . x) / L(i, i). Rows are taken kRows at
  // a time: their dots with the part of x solved before the block share its loads, then the
  // block's own small triangle, row by row. b is read at i before x is written at i (they may
  // alias).
  constexpr int kRows = 8;
  int i = 0;
  for (; i + kRows <= size_; i += kRows) {
    const double* r[kRows];
    for (int j = 0; j < kRows; ++j) r[j] = row(i + j);
    double d[kRows];
    block_dots<kRows>(r, x, i, d);
    for (int j = 0; j < kRows; ++j) {
      double sum = b[i + j] - d[j];
      for (int m = 0; m < j; ++m) sum -= r[j][i + m] * x[i + m];
      x[i + j] = sum / r[j][i + j];
    }
  }
  for (; i < size_; ++i) {
    const double* li = row(i);
    const double dot = i == 0 ? 0.0 : ConstMap(li, i).dot(ConstMap(x, i));
    x[i] = (b[i] - dot) / li[i];
  }
}

void SlidingCholesky::backward_solve(double* x) const {
  // L^T x = b by columns of L^T = rows of L, so every access is contiguous (axpy form). Rows
  // are taken eight at a time: their small triangle first, then one pass subtracts all eight
  // from the entries below, loading and storing each entry of x once instead of eight times.
  // The subtractions keep the one-row order, so the result is the same to the bit.
  constexpr int kRows = 8;
  int i = size_ - 1;
  for (; i >= kRows; i -= kRows) {
    const double* r[kRows];
    double v[kRows];
    for (int j = 0; j < kRows; ++j) {
      r[j] = row(i - j);
      double value = x[i - j];
      for (int m = 0; m < j; ++m) value = value - v[m] * r[m][i - j];
      v[j] = value / r[j][i - j];
    }
    for (int j = 0; j < kRows; ++j) x[i - j] = v[j];
    for (int k = 0; k <= i - kRows; ++k) {
      x[k] = x[k] - v[0] * r[0][k] - v[1] * r[1][k] - v[2] * r[2][k] - v[3] * r[3][k] -
             v[4] * r[4][k] - v[5] * r[5][k] - v[6] * r[6][k] - v[7] * r[7][k];
    }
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
