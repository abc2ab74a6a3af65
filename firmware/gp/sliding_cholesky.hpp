#pragma once
// Lower Cholesky factor L of a sliding window's covariance matrix (oldest sample first), in
// packed row-major storage: row i holds L(i, 0..i) at offset i(i+1)/2. Half the memory of a
// square matrix (163 kB instead of 323 kB at 201 rows) and each row is contiguous.
//
// Append (new newest sample) adds one row: the caller computes it with forward_solve(), O(n^2).
// Drop oldest removes row/column 0: the trailing block becomes chol(L22 L22' + l1 l1'), a rank-1
// *update* (Givens rotations, stable), after which the rows move up by one. O(n^2).
// Pop newest removes the last row, O(1).
#include "firmware/common/dimensions.hpp"

namespace needle::gp {

class SlidingCholesky {
 public:
  // Window of n_D samples plus the one appended before the oldest is dropped.
  static constexpr int kCapacity = kGpWindow + 1;
  static constexpr int kPackedSize = kCapacity * (kCapacity + 1) / 2;

  void clear() { size_ = 0; }
  int size() const { return size_; }

  // L(i, j) for 0 <= j <= i < size().
  double at(int i, int j) const { return packed_[row_start(i) + j]; }
  const double* row(int i) const { return packed_ + row_start(i); }

  // x = L^-1 b over the first size() entries. x and b may be the same array.
  void forward_solve(const double* b, double* x) const;
  // x = L^-T x in place over the first size() entries.
  void backward_solve(double* x) const;

  // Appends row [off_diagonal(0..size()-1), diagonal]. False (and no change) if full or the
  // diagonal is not positive and finite.
  bool append_row(const double* off_diagonal, double diagonal);
  // Removes the newest row.
  void pop_newest();
  // Removes the oldest row and column and re-factors the rest by a rank-1 update.
  void drop_oldest();
  // After drop_oldest(): turns v with L v = b (old size) into v' with L' v' = b minus its first
  // entry (new size), in place, O(n), by the same rotations: [L22 l1] Q = [L22' 0] gives
  // b2 = L22 v2 + l1 v0 = L22' (Q^T [v2; v0]), so v' is Q^T [v2; v0] without its last entry.
  void carry_through_drop(double* v) const;

  // Sum of log L(i, i): half the log determinant of the factored matrix.
  double half_log_determinant() const;

 private:
  static constexpr int row_start(int i) { return i * (i + 1) / 2; }

  double packed_[kPackedSize];
  double rotation_cos_[kCapacity];  // the Givens rotations of drop_oldest()
  double rotation_sin_[kCapacity];
  int size_ = 0;
};

}  // namespace needle::gp
