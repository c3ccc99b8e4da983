#include "rbf_internal.h"
#include "triangular_internal.h"

namespace riskmpc {
namespace internal {

// Four by four tiles, each four column loads, a transpose in registers and
// four column stores; the diagonal tiles and the last n % 4 rows one entry
// at a time. Entry by entry, with strided reads, the mirror took about a
// third of a window update at M = 500.
void MirrorLower(double* a, Eigen::Index ld, int n) {
  const int n4 = n & ~3;
  for (int c0 = 0; c0 < n4; c0 += 4) {
    for (int r0 = c0 + 4; r0 < n4; r0 += 4) {
      // k_j[i] = a(r0 + i, c0 + j).
      const Double4 k0 = *FourAt(a + c0 * ld + r0);
      const Double4 k1 = *FourAt(a + (c0 + 1) * ld + r0);
      const Double4 k2 = *FourAt(a + (c0 + 2) * ld + r0);
      const Double4 k3 = *FourAt(a + (c0 + 3) * ld + r0);
      const Double4 t0 = RISKMPC_SHUFFLE4(k0, k1, 0, 4, 2, 6);
      const Double4 t1 = RISKMPC_SHUFFLE4(k0, k1, 1, 5, 3, 7);
      const Double4 t2 = RISKMPC_SHUFFLE4(k2, k3, 0, 4, 2, 6);
      const Double4 t3 = RISKMPC_SHUFFLE4(k2, k3, 1, 5, 3, 7);
      // Row i of the tile goes to column r0 + i, rows c0 .. c0 + 3.
      *FourAt(a + r0 * ld + c0) = RISKMPC_SHUFFLE4(t0, t2, 0, 1, 4, 5);
      *FourAt(a + (r0 + 1) * ld + c0) = RISKMPC_SHUFFLE4(t1, t3, 0, 1, 4, 5);
      *FourAt(a + (r0 + 2) * ld + c0) = RISKMPC_SHUFFLE4(t0, t2, 2, 3, 6, 7);
      *FourAt(a + (r0 + 3) * ld + c0) = RISKMPC_SHUFFLE4(t1, t3, 2, 3, 6, 7);
    }
  }
  for (int c = 1; c < n; ++c) {
    double* col = a + c * ld;
    // Rows above c's diagonal tile came from the tiles (for c < n4).
    for (int r = c < n4 ? (c & ~3) : 0; r < c; ++r) col[r] = a[r * ld + c];
  }
}

void PrepareForSolves(Eigen::MatrixXd* factor, int n,
                      Eigen::VectorXd* inv_diag) {
  inv_diag->head(n) = factor->diagonal().head(n).cwiseInverse();
  MirrorLower(factor->data(), factor->rows(), n);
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
      *FourAt(x + i) = *FourAt(x + i) - *FourAt(c0 + i) * x0 -
                       *FourAt(c1 + i) * x1 - *FourAt(c2 + i) * x2 -
                       *FourAt(c3 + i) * x3;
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
      *FourAt(x + i) = *FourAt(x + i) - *FourAt(c3 + i) * x3 -
                       *FourAt(c2 + i) * x2 - *FourAt(c1 + i) * x1 -
                       *FourAt(c0 + i) * x0;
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
