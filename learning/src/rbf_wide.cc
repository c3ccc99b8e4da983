#include "rbf_internal.h"

namespace riskmpc {
namespace internal {

bool Avx512Available() {
#if RISKMPC_HAVE_AVX512_TARGET
  static const bool available = __builtin_cpu_supports("avx512f");
  return available;
#else
  return false;
#endif
}

#if RISKMPC_HAVE_AVX512_TARGET
namespace {

RISKMPC_INLINE const UnalignedDouble8& Eight(const double* p) {
  return *reinterpret_cast<const UnalignedDouble8*>(p);
}
RISKMPC_INLINE UnalignedDouble8& Eight(double* p) {
  return *reinterpret_cast<UnalignedDouble8*>(p);
}

// The whole packets of eight, then RbfVector's code for the rest (at most
// seven points, so one or two packets of four and the tail).
RISKMPC_AVX512_TARGET void RbfVectorEight(const double* q, const Matrix& points,
                                          int n, double sf2, double* k) {
  const int d = static_cast<int>(points.cols());
  const double* p = points.data();
  const Eigen::Index ld = points.rows();
  const int eights = n & ~7;
  int i = 0;
  for (; i + 24 <= eights; i += 24) RbfPackets<8, 3>(q, p, ld, d, i, sf2, k);
  for (; i + 16 <= eights; i += 16) RbfPackets<8, 2>(q, p, ld, d, i, sf2, k);
  for (; i < eights; i += 8) RbfPackets<8, 1>(q, p, ld, d, i, sf2, k);
  const int blocked = n & ~3;
  const int tail = n - blocked;
  const int packets = tail > 0 && ld >= blocked + 4 ? blocked + 4 : blocked;
  for (; i < packets; i += 4) {
    Double4 r2 = {0.0, 0.0, 0.0, 0.0};
    for (int j = 0; j < d; ++j) {
      const Double4 v = Four(p + j * ld + i) - q[j];
      AddSquare(v, &r2);
    }
    r2 *= -0.5;
    ExpKernelRangeOf<Double4, Bits4>(r2);
    r2 *= sf2;
    if (i < blocked) {
      Four(k + i) = r2;
    } else {
      for (int a = 0; a < tail; ++a) k[i + a] = r2[a];
    }
  }
  if (packets == blocked && tail > 0) {
    Double4 r2 = {0.0, 0.0, 0.0, 0.0};
    for (int j = 0; j < d; ++j) {
      Double4 v = {0.0, 0.0, 0.0, 0.0};
      for (int a = 0; a < tail; ++a) v[a] = p[j * ld + blocked + a] - q[j];
      AddSquare(v, &r2);
    }
    r2 *= -0.5;
    ExpKernelRangeOf<Double4, Bits4>(r2);
    for (int a = 0; a < tail; ++a) k[blocked + a] = sf2 * r2[a];
  }
}

}  // namespace
#endif

void RbfVectorWide(const double* q, const Matrix& points, int n, double sf2,
                   double* k) {
#if RISKMPC_HAVE_AVX512_TARGET
  if (Avx512Available()) {
    RbfVectorEight(q, points, n, sf2, k);
    return;
  }
#endif
  RbfVector(q, points, n, sf2, k);
}

}  // namespace internal
}  // namespace riskmpc
