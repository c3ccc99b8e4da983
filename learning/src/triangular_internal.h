// Triangular solves with one right-hand side for the GPs' Cholesky factors,
// in place. Internal to learning/.
//
// Why not Eigen's: for one vector of 50 entries its blocked solves took 74 %
// of a prediction with both Jacobians (the solve with L^T alone 39 %,
// running along the rows of a column-major factor). The owners keep L^T in
// the strict upper triangle of the factor's storage (MirrorLower), so both
// solves run down contiguous columns, in blocks of four with the vector
// types of rbf_internal.h; and they keep the reciprocals of the diagonal,
// because a division on a solve's dependency chain costs about three
// multiplications.
//
//   internal::PrepareForSolves(&factor, n, &inv_diag);  // after each change
//   internal::SolveLower(factor.data(), factor.rows(), n, inv_diag, v);
//   internal::SolveUpper(factor.data(), factor.rows(), n, inv_diag,
//                        v);  // v = (L L^T)^-1 b
#ifndef RISKMPC_LEARNING_SRC_TRIANGULAR_INTERNAL_H_
#define RISKMPC_LEARNING_SRC_TRIANGULAR_INTERNAL_H_

#include <Eigen/Core>

namespace riskmpc {
namespace internal {

// Matrices are column-major with leading dimension `ld`; n x n is used.

// a(c, r) = a(r, c) for r > c: the strict upper triangle becomes the
// transpose of the strict lower one.
void MirrorLower(double* a, Eigen::Index ld, int n);
// What the solves need of a freshly changed lower factor (its top-left n x
// n block): the mirror and inv_diag->head(n) = 1 / diagonal
// (inv_diag->size() >= n).
void PrepareForSolves(Eigen::MatrixXd* factor, int n,
                      Eigen::VectorXd* inv_diag);
// L x = b with L the lower triangle of `l`; inv_diag[i] = 1 / l(i, i).
// x holds b on entry.
void SolveLower(const double* l, Eigen::Index ld, int n, const double* inv_diag,
                double* x);
// U x = b with U the upper triangle of `u` (for a mirrored factor,
// U = L^T); inv_diag[i] = 1 / u(i, i).
void SolveUpper(const double* u, Eigen::Index ld, int n, const double* inv_diag,
                double* x);

}  // namespace internal
}  // namespace riskmpc

#endif  // RISKMPC_LEARNING_SRC_TRIANGULAR_INTERNAL_H_
