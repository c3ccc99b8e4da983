#include "rbf_internal.h"
#include "triangular_internal.h"

namespace riskmpc {
namespace internal {

// O(n^2) with strided reads: at M = 500 it is a third of a window update
// (about 70 of 200 us), at M = 50 about 1 of 5.5 us.
void MirrorLower(double* a, Eigen::Index ld, int n) {
  for (int c = 1; c < n; ++c) {
    double* col = a + c * ld;
    for (int r = 0; r < c; ++r) col[r] = a[r * ld + c];
  }
}

// Column j starts at l + j * ld. Per block of four columns: the 4 x 4
// diagonal block, then the entries below lose the four solved unknowns at
// once (each loaded and stored once per block).
void SolveLower(const double* l, Eigen::Index ld, int n, const double* inv_diag,
                double* x) {
  int j = 0;
  for (; j + 4 <= n; j += 4) {
    const double* c0 = l + j * ld;
    const double* c1 = c0 + ld;
    const double* c2 = c1 + ld;
    const double* c3 = c2 + ld;
    const double x0 = x[j] * inv_diag[j];
    const double x1 = (x[j + 1] - c0[j + 1] * x0) * inv_diag[j + 1];
    const double x2 =
        (x[j + 2] - c0[j + 2] * x0 - c1[j + 2] * x1) * inv_diag[j + 2];
    const double x3 =
        (x[j + 3] - c0[j + 3] * x0 - c1[j + 3] * x1 - c2[j + 3] * x2) *
        inv_diag[j + 3];
    x[j] = x0;
    x[j + 1] = x1;
    x[j + 2] = x2;
    x[j + 3] = x3;
    int i = j + 4;
    for (; i + 4 <= n; i += 4) {
      Four(x + i) = Four(x + i) - Four(c0 + i) * x0 - Four(c1 + i) * x1 -
                    Four(c2 + i) * x2 - Four(c3 + i) * x3;
    }
    for (; i < n; ++i) {
      x[i] = x[i] - c0[i] * x0 - c1[i] * x1 - c2[i] * x2 - c3[i] * x3;
    }
  }
  for (; j < n; ++j) {
    const double* c = l + j * ld;
    const double xj = x[j] * inv_diag[j];
    x[j] = xj;
    for (int i = j + 1; i < n; ++i) x[i] -= c[i] * xj;
  }
}

// The mirror image of SolveLower: blocks of four columns from the right,
// the entries above a block losing its four unknowns at once; the n % 4
// columns on the left last, one at a time.
void SolveUpper(const double* u, Eigen::Index ld, int n, const double* inv_diag,
                double* x) {
  const int left = n % 4;
  for (int j = n - 4; j >= left; j -= 4) {
    const double* c0 = u + j * ld;
    const double* c1 = c0 + ld;
    const double* c2 = c1 + ld;
    const double* c3 = c2 + ld;
    const double x3 = x[j + 3] * inv_diag[j + 3];
    const double x2 = (x[j + 2] - c3[j + 2] * x3) * inv_diag[j + 2];
    const double x1 =
        (x[j + 1] - c3[j + 1] * x3 - c2[j + 1] * x2) * inv_diag[j + 1];
    const double x0 =
        (x[j] - c3[j] * x3 - c2[j] * x2 - c1[j] * x1) * inv_diag[j];
    x[j] = x0;
    x[j + 1] = x1;
    x[j + 2] = x2;
    x[j + 3] = x3;
    int i = 0;
    for (; i + 4 <= j; i += 4) {
      Four(x + i) = Four(x + i) - Four(c3 + i) * x3 - Four(c2 + i) * x2 -
                    Four(c1 + i) * x1 - Four(c0 + i) * x0;
    }
    for (; i < j; ++i) {
      x[i] = x[i] - c3[i] * x3 - c2[i] * x2 - c1[i] * x1 - c0[i] * x0;
    }
  }
  for (int j = left - 1; j >= 0; --j) {
    const double* c = u + j * ld;
    const double xj = x[j] * inv_diag[j];
    x[j] = xj;
    for (int i = 0; i < j; ++i) x[i] -= c[i] * xj;
  }
}

}  // namespace internal
}  // namespace riskmpc
