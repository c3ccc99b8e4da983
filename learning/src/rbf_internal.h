// Shared pieces of the exact and sparse GPs: the RBF kernel vector, its input
// gradient contracted with weights, scratch memory. Internal to learning/.
#ifndef RISKMPC_LEARNING_SRC_RBF_INTERNAL_H_
#define RISKMPC_LEARNING_SRC_RBF_INTERNAL_H_

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "riskmpc/core/types.h"

namespace riskmpc {
namespace internal {

// Stack scratch for up to kStackPoints points (three vectors), heap beyond.
constexpr int kStackPoints = 1024;
class Scratch {
 public:
  Scratch(int n, int vectors) : n_(n) {
    if (n * vectors > kStackBuffer) heap_.resize(n * vectors);
    data_ = heap_.empty() ? stack_ : heap_.data();
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  double* vec(int i) { return data_ + i * n_; }

 private:
  static constexpr int kStackBuffer = 3 * kStackPoints;
  double stack_[kStackBuffer];
  std::vector<double> heap_;
  double* data_;
  int n_;
};

// Squared scaled distance beyond which the RBF kernel counts as zero.
constexpr double kFarSquared = 1200.0;

// k_i = sf2 exp(-0.5 ||q - P_i||^2), with P (rows >= n, d columns: point i
// is row i) and q already divided by the lengthscales. One column per input
// dimension, so every loop runs down contiguous memory and vectorises.
inline void RbfVector(const double* q, const Matrix& points, int n, double sf2,
                      double* k) {
  const int d = static_cast<int>(points.cols());
  Eigen::Map<Eigen::ArrayXd> r2(k, n);
  r2 = (points.col(0).head(n).array() - q[0]).square();
  for (int j = 1; j < d; ++j) {
    r2 += (points.col(j).head(n).array() - q[j]).square();
  }
  // Eigen's vectorised exp: several times faster than n calls to std::exp,
  // and the exponentials dominate prediction at small M. It runs on blocks of
  // four, the tail padded, because on a dynamic-size array Eigen computes the
  // unaligned head and the tail with libm's scalar exp (a fifth of a
  // prediction at M = 50). Beyond kFarSquared the kernel is below 1e-260 sf2
  // and is set to zero: the exact value would soon be subnormal, and
  // subnormal arithmetic runs about a hundred times slower (it did, at
  // learned lengthscales far below the data's spread). Clamping there and
  // subtracting a hair more than exp(-kFarSquared / 2) zeroes those entries
  // (the margin covers the last bit in which exp's evaluations may differ)
  // and moves the others by less than 3e-261 sf2, below the last bit of any
  // entry that matters. Arithmetic only: a select() here was evaluated one
  // entry at a time through the stack (a fifth of the kernel's time in a
  // control step).
  static const double exp_far = std::exp(-0.5 * kFarSquared) * (1.0 + 1e-9);
  auto kernel = [sf2](const Eigen::Array4d& d2) -> Eigen::Array4d {
    return sf2 * ((-0.5 * d2.min(kFarSquared)).exp() - exp_far).max(0.0);
  };
  int i = 0;
  for (; i + 4 <= n; i += 4) r2.segment<4>(i) = kernel(r2.segment<4>(i));
  if (i < n) {
    Eigen::Array4d tail = Eigen::Array4d::Constant(kFarSquared);
    tail.head(n - i) = r2.segment(i, n - i);
    r2.segment(i, n - i) = kernel(tail).head(n - i);
  }
}

// With c_i = w_i k_i: g_j = sum_i w_i dk_i/dq_j = sum_i c_i P_ij - q_j sum c.
inline void RbfGradient(const double* q, const Matrix& points, int n,
                        const double* c, double* g) {
  const int d = static_cast<int>(points.cols());
  Eigen::Map<const Vector> cv(c, n);
  const double sum_c = cv.sum();
  for (int j = 0; j < d; ++j) {
    g[j] = points.col(j).head(n).dot(cv) - q[j] * sum_c;
  }
}

inline std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6g", v);
  return buf;
}

// Checks that every entry of A is finite; names the first offender.
inline bool AllFinite(const Matrix& a, const char* name, std::string* error) {
  for (int r = 0; r < a.rows(); ++r) {
    for (int c = 0; c < a.cols(); ++c) {
      if (!std::isfinite(a(r, c))) {
        if (error) {
          *error = std::string(name) + "(" + std::to_string(r) + ", " +
                   std::to_string(c) + ") is " + Num(a(r, c)) +
                   ": all data must be finite";
        }
        return false;
      }
    }
  }
  return true;
}

}  // namespace internal
}  // namespace riskmpc

#endif  // RISKMPC_LEARNING_SRC_RBF_INTERNAL_H_
