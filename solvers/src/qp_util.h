// Internal to the sqp solver: what its two QP solvers (dense_qp.h,
// dual_active_set_qp.h) both need. Both read exact quantities only (a
// maximum of magnitudes, the positions of nonzeros), so either solver's
// rounding is its own.
//
//   std::vector<int> prefix;
//   internal::NonzeroPrefixLengths(A, &prefix);  // row r: A(r, j) = 0, j >=
//   prefix[r] const double size = internal::InfNorm(x);
#ifndef RISKMPC_SOLVERS_SRC_QP_UTIL_H_
#define RISKMPC_SOLVERS_SRC_QP_UTIL_H_

#include <Eigen/Core>
#include <vector>

#include "nlp_evaluator.h"

namespace riskmpc {
namespace internal {

// The largest magnitude of v; 0 for an empty vector.
inline double InfNorm(const Eigen::VectorXd& v) {
  return v.size() > 0 ? v.lpNorm<Eigen::Infinity>() : 0.0;
}

// For each row of A the length of its nonzero prefix (one past its last
// nonzero, 0 for a zero row): a receding-horizon constraint on stage k
// involves only the first k controls. Keeps the vector's capacity.
inline void NonzeroPrefixLengths(const RowMajorMatrix& A,
                                 std::vector<int>* prefix) {
  const int m = static_cast<int>(A.rows());
  prefix->assign(m, 0);
  for (int r = 0; r < m; ++r) {
    for (int c = static_cast<int>(A.cols()) - 1; c >= 0; --c) {
      if (A(r, c) != 0.0) {
        (*prefix)[r] = c + 1;
        break;
      }
    }
  }
}

}  // namespace internal
}  // namespace riskmpc

#endif  // RISKMPC_SOLVERS_SRC_QP_UTIL_H_
