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

// Eight lanes only where this file is compiled with FMA: then both widths
// fuse the exponential's multiply-adds alike and give the same values, so
// a binary gives the same closed loop on every CPU it runs on. (In a
// baseline x86-64 build the four-lane path has no FMA while the AVX-512
// function would.)
#if RISKMPC_HAVE_AVX512_TARGET && defined(__FMA__)
#define RISKMPC_KERNEL_EIGHT_LANES 1
#else
#define RISKMPC_KERNEL_EIGHT_LANES 0
#endif

#if RISKMPC_KERNEL_EIGHT_LANES
namespace {

// The whole packets of eight (in groups of three, then two, then one),
// then RbfVector's end for the rest (at most seven points: one or two
// packets of four, or one and the tail).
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
  RbfVectorFourFrom(q, points, n, i, sf2, k);
}

}  // namespace
#endif

void RbfVectorWide(const double* q, const Matrix& points, int n, double sf2,
                   double* k) {
#if RISKMPC_KERNEL_EIGHT_LANES
  if (Avx512Available()) {
    RbfVectorEight(q, points, n, sf2, k);
    return;
  }
#endif
  RbfVector(q, points, n, sf2, k);
}

}  // namespace internal
}  // namespace riskmpc
