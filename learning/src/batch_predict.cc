#include "batch_internal.h"
#include "rbf_internal.h"

namespace riskmpc {
namespace internal {
namespace {

// Kernel rows i0 .. i0 + R - 1: their R x kPackets exponentials are
// independent, so they overlap in the pipeline (one row's thirteen-step
// polynomial alone would leave the FMA units idle).
template <int W, int R>
RISKMPC_INLINE void KernelRows(const BatchChunkArgs& a, const double* qz,
                               int i0, double* kr) {
  typedef typename Lanes<W>::V V;
  typedef typename Lanes<W>::B B;
  constexpr int kPackets = kBatchLanes / W;
  V r2[R][kPackets] = {};
  for (int j = 0; j < a.d; ++j) {
    V q[kPackets];
    for (int p = 0; p < kPackets; ++p) {
      q[p] = Lanes<W>::At(qz + j * kBatchLanes + W * p);
    }
    for (int r = 0; r < R; ++r) {
      const double pij = a.points[j * a.pld + i0 + r];
      for (int p = 0; p < kPackets; ++p) {
        const V diff = q[p] - pij;
        AddSquare(diff, &r2[r][p]);
      }
    }
  }
  for (int r = 0; r < R; ++r) {
    for (int p = 0; p < kPackets; ++p) r2[r][p] *= -0.5;
  }
  // Four interleaved exponentials at a time (eight would spill registers).
  V* flat = &r2[0][0];
  constexpr int kCount = R * kPackets;
  constexpr int kGroup = kCount < 4 ? kCount : 4;
  static_assert(kCount % kGroup == 0, "whole groups");
  for (int e = 0; e < kCount; e += kGroup) {
    ExpKernelRangeMany<V, B, kGroup, W == 8 || kFourLanesInOneRegister>(flat +
                                                                        e);
  }
  for (int r = 0; r < R; ++r) {
    for (int p = 0; p < kPackets; ++p) {
      Lanes<W>::At(kr + (i0 + r) * kBatchLanes + W * p) = a.sf2 * r2[r][p];
    }
  }
}

// Forward substitution for rows i0 .. i0 + R - 1 of L v = k* (v over k* in
// kr): first the columns j < i0, where every v_j is known and the R x
// kPackets sums are independent (each v_j loaded once for R rows), then the
// R x R diagonal block in order.
template <int W, int R>
RISKMPC_INLINE void SubstituteRows(const BatchChunkArgs& a, int i0, double* kr,
                                   typename Lanes<W>::V* ss) {
  typedef typename Lanes<W>::V V;
  constexpr int kPackets = kBatchLanes / W;
  const double* row[R];  // L_ij = row[r][j] (mirrored factor)
  V acc[R][kPackets];
  for (int r = 0; r < R; ++r) {
    row[r] = a.factor + (i0 + r) * a.ld;
    for (int p = 0; p < kPackets; ++p) {
      acc[r][p] = Lanes<W>::At(kr + (i0 + r) * kBatchLanes + W * p);
    }
  }
  for (int j = 0; j < i0; ++j) {
    for (int p = 0; p < kPackets; ++p) {
      const V x = Lanes<W>::At(kr + j * kBatchLanes + W * p);
      for (int r = 0; r < R; ++r) acc[r][p] -= row[r][j] * x;
    }
  }
  for (int r = 0; r < R; ++r) {
    for (int p = 0; p < kPackets; ++p) {
      for (int c = 0; c < r; ++c) {
        acc[r][p] -=
            row[r][i0 + c] * Lanes<W>::At(kr + (i0 + c) * kBatchLanes + W * p);
      }
      const V v = acc[r][p] * a.inv_diag[i0 + r];
      Lanes<W>::At(kr + (i0 + r) * kBatchLanes + W * p) = v;
      ss[p] += v * v;
    }
  }
}

template <int W>
RISKMPC_INLINE void PredictChunkOf(const BatchChunkArgs& a, const double* qz,
                                   double* kr, double* mean_sum,
                                   double* sum_sq) {
  typedef typename Lanes<W>::V V;
  constexpr int kPackets = kBatchLanes / W;
  // Rows per block: eight vector accumulators in flight keep both FMA units
  // busy and leave registers for the operands.
  constexpr int kRows = 8 / kPackets;
  const int n = a.n;
  const int blocked = n - n % kRows;
  for (int i = 0; i < blocked; i += kRows) KernelRows<W, kRows>(a, qz, i, kr);
  for (int i = blocked; i < n; ++i) KernelRows<W, 1>(a, qz, i, kr);
  for (int o = 0; o < a.num_alpha; ++o) {
    const double* alpha = a.alpha + o * a.ald;
    V acc[2][kPackets] = {};
    for (int i = 0; i < n; ++i) {
      for (int p = 0; p < kPackets; ++p) {
        acc[i & 1][p] += alpha[i] * Lanes<W>::At(kr + i * kBatchLanes + W * p);
      }
    }
    for (int p = 0; p < kPackets; ++p) {
      Lanes<W>::At(mean_sum + o * kBatchLanes + W * p) = acc[0][p] + acc[1][p];
    }
  }
  if (!a.variance) return;
  V ss[kPackets] = {};
  for (int i = 0; i < blocked; i += kRows) {
    SubstituteRows<W, kRows>(a, i, kr, ss);
  }
  for (int i = blocked; i < n; ++i) SubstituteRows<W, 1>(a, i, kr, ss);
  for (int p = 0; p < kPackets; ++p) Lanes<W>::At(sum_sq + W * p) = ss[p];
}

void PredictChunkFour(const BatchChunkArgs& a, const double* qz, double* kr,
                      double* mean_sum, double* sum_sq) {
  PredictChunkOf<4>(a, qz, kr, mean_sum, sum_sq);
}

#if RISKMPC_HAVE_AVX512_TARGET
RISKMPC_AVX512_TARGET void PredictChunkEight(const BatchChunkArgs& a,
                                             const double* qz, double* kr,
                                             double* mean_sum, double* sum_sq) {
  PredictChunkOf<8>(a, qz, kr, mean_sum, sum_sq);
}
#endif

}  // namespace

bool BatchIsaAvailable(BatchIsa isa) {
  if (isa == BatchIsa::kFourLanes) return true;
  return Avx512Available();
}

BatchIsa BestBatchIsa() {
  return BatchIsaAvailable(BatchIsa::kEightLanes) ? BatchIsa::kEightLanes
                                                  : BatchIsa::kFourLanes;
}

void PredictChunk(const BatchChunkArgs& args, const double* qz, double* kr,
                  double* mean_sum, double* sum_sq, BatchIsa isa) {
#if RISKMPC_HAVE_AVX512_TARGET
  if (isa == BatchIsa::kEightLanes) {
    PredictChunkEight(args, qz, kr, mean_sum, sum_sq);
    return;
  }
#endif
  PredictChunkFour(args, qz, kr, mean_sum, sum_sq);
}

}  // namespace internal
}  // namespace riskmpc
