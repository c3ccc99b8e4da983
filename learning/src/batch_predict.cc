#include "batch_internal.h"
#include "rbf_internal.h"

namespace riskmpc {
namespace internal {
namespace {

// The batch's exponential: the table's on eight lanes, the kernel vector's
// on four (AVX2 has no lane permutation of four doubles by index).
template <int W, int P>
RISKMPC_INLINE void Exp(typename Lanes<W>::V* v) {
  typedef typename Lanes<W>::V V;
  typedef typename Lanes<W>::B B;
  if constexpr (W == 8) {
    ExpRangeMany<V, B, P, true, 4>(v);
  } else {
    ExpKernelRangeMany<V, B, P, kInOneRegister<W>>(v);
  }
}

// Kernel rows i0 .. i0 + R - 1 for the first P vectors of W lanes of the
// chunk: their R x P exponentials are independent, so they overlap in the
// pipeline (one row's polynomial alone would leave the FMA units idle).
template <int W, int P, int R>
RISKMPC_INLINE void KernelRows(const BatchChunkArgs& a, const double* qz,
                               int i0, double* kr) {
  typedef typename Lanes<W>::V V;
  V r2[R][P] = {};
  for (int j = 0; j < a.d; ++j) {
    V q[P];
    for (int p = 0; p < P; ++p) {
      q[p] = *Lanes<W>::At(qz + j * kBatchLanes + W * p);
    }
    for (int r = 0; r < R; ++r) {
      const double pij = a.points[j * a.pld + i0 + r];
      for (int p = 0; p < P; ++p) {
        const V diff = q[p] - pij;
        // Fused (no AddSquare): the batch's values need not match the
        // kernel vector's bit for bit, and the fused sum is the closer one.
        r2[r][p] += diff * diff;
      }
    }
  }
  for (int r = 0; r < R; ++r) {
    for (int p = 0; p < P; ++p) r2[r][p] *= -0.5;
  }
  // Interleaved exponentials: four at a time in sixteen registers (eight
  // would spill), eight in AVX-512's thirty-two.
  V* flat = &r2[0][0];
  constexpr int kCount = R * P;
  constexpr int kMaxGroup = W == 8 ? 8 : 4;
  constexpr int kGroup = kCount < kMaxGroup ? kCount : kMaxGroup;
  constexpr int kWhole = kCount - kCount % kGroup;
  for (int e = 0; e < kWhole; e += kGroup) Exp<W, kGroup>(flat + e);
  if constexpr (kWhole < kCount) Exp<W, kCount - kWhole>(flat + kWhole);
  for (int r = 0; r < R; ++r) {
    for (int p = 0; p < P; ++p) {
      *Lanes<W>::At(kr + (i0 + r) * kBatchLanes + W * p) = a.sf2 * r2[r][p];
    }
  }
}

// Forward substitution for rows i0 .. i0 + R - 1 of L v = k* (v over k* in
// kr): first the columns j < i0, where every v_j is known and the R x P
// sums are independent (each v_j loaded once for R rows), then the R x R
// diagonal block in order.
template <int W, int P, int R>
RISKMPC_INLINE void SubstituteRows(const BatchChunkArgs& a, int i0, double* kr,
                                   typename Lanes<W>::V* ss) {
  typedef typename Lanes<W>::V V;
  const double* row[R];  // L_ij = row[r][j] (mirrored factor)
  V acc[R][P];
  for (int r = 0; r < R; ++r) {
    row[r] = a.factor + (i0 + r) * a.ld;
    for (int p = 0; p < P; ++p) {
      acc[r][p] = *Lanes<W>::At(kr + (i0 + r) * kBatchLanes + W * p);
    }
  }
  for (int j = 0; j < i0; ++j) {
    V x[P];
    for (int p = 0; p < P; ++p) {
      x[p] = *Lanes<W>::At(kr + j * kBatchLanes + W * p);
      // Each v_j loaded once: left to itself, GCC folds the load into every
      // row's multiply-add, and the loads, not the FMAs, set the pace.
      if (kInOneRegister<W>) RISKMPC_PIN_REGISTER(x[p]);
    }
    for (int r = 0; r < R; ++r) {
      const double l = row[r][j];
      for (int p = 0; p < P; ++p) acc[r][p] -= l * x[p];
    }
  }
  // The block's v stay in registers until all are known: through memory,
  // each row would wait for the previous row's store to be forwarded.
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r) {
#pragma GCC unroll 4
    for (int p = 0; p < P; ++p) {
#pragma GCC unroll 8
      for (int c = 0; c < r; ++c) acc[r][p] -= row[r][i0 + c] * acc[c][p];
      acc[r][p] *= a.inv_diag[i0 + r];
      ss[p] += acc[r][p] * acc[r][p];
    }
  }
  for (int r = 0; r < R; ++r) {
    for (int p = 0; p < P; ++p) {
      *Lanes<W>::At(kr + (i0 + r) * kBatchLanes + W * p) = acc[r][p];
    }
  }
}

// The last rem <= R kernel rows as one block: one row alone would be a
// lone exponential.
template <int W, int P, int R>
RISKMPC_INLINE void LastKernelRows(const BatchChunkArgs& a, const double* qz,
                                   int i0, int rem, double* kr) {
  if constexpr (R > 0) {
    if (rem != R) return LastKernelRows<W, P, R - 1>(a, qz, i0, rem, kr);
    KernelRows<W, P, R>(a, qz, i0, kr);
  }
}

// Substitution rows 0 .. rows - 1 (rows <= R) as one block.
template <int W, int P, int R>
RISKMPC_INLINE void FirstSubstituteRows(const BatchChunkArgs& a, int rows,
                                        double* kr, typename Lanes<W>::V* ss) {
  if constexpr (R > 0) {
    if (rows != R) return FirstSubstituteRows<W, P, R - 1>(a, rows, kr, ss);
    SubstituteRows<W, P, R>(a, 0, kr, ss);
  }
}

// The first P vectors of W lanes of the chunk (P * W <= kBatchLanes).
template <int W, int P>
RISKMPC_INLINE void PredictChunkOf(const BatchChunkArgs& a, const double* qz,
                                   double* kr, double* mean_sum,
                                   double* sum_sq) {
  typedef typename Lanes<W>::V V;
  static_assert(P * W <= kBatchLanes, "a chunk's lanes");
  // Rows per block: eight vector accumulators in flight keep both FMA units
  // busy and leave registers for the operands.
  constexpr int kRows = 8 / P;
  const int n = a.n;
  const int blocked = n - n % kRows;
  for (int i = 0; i < blocked; i += kRows) {
    KernelRows<W, P, kRows>(a, qz, i, kr);
  }
  LastKernelRows<W, P, kRows - 1>(a, qz, blocked, n - blocked, kr);
  for (int o = 0; o < a.num_alpha; ++o) {
    const double* alpha = a.alpha + o * a.ald;
    // Eight partial sums: fewer would be chains of dependent multiply-adds.
    constexpr int kSums = 8 / P;
    V acc[kSums][P] = {};
    const int whole = n - n % kSums;
    for (int i = 0; i < whole; i += kSums) {
      for (int s = 0; s < kSums; ++s) {
        for (int p = 0; p < P; ++p) {
          acc[s][p] +=
              alpha[i + s] * *Lanes<W>::At(kr + (i + s) * kBatchLanes + W * p);
        }
      }
    }
    for (int i = whole; i < n; ++i) {
      for (int p = 0; p < P; ++p) {
        acc[i - whole][p] +=
            alpha[i] * *Lanes<W>::At(kr + i * kBatchLanes + W * p);
      }
    }
    for (int p = 0; p < P; ++p) {
      for (int s = 1; s < kSums; ++s) acc[0][p] += acc[s][p];
      *Lanes<W>::At(mean_sum + o * kBatchLanes + W * p) = acc[0][p];
    }
  }
  if (!a.variance) return;
  V ss[P] = {};
  // Eight rows per substitution block on two eight-lane vectors: sixteen
  // accumulators fit AVX-512's registers, and fewer blocks mean fewer
  // serial diagonal blocks.
  constexpr int kSubRows = W == 8 && P == 2 ? 8 : kRows;
  // The n % kSubRows rows left over go first, where no columns lie left of
  // them: at the end their few sums would be long dependent chains.
  const int first = n % kSubRows;
  FirstSubstituteRows<W, P, kSubRows - 1>(a, first, kr, ss);
  for (int i = first; i < n; i += kSubRows) {
    SubstituteRows<W, P, kSubRows>(a, i, kr, ss);
  }
  for (int p = 0; p < P; ++p) *Lanes<W>::At(sum_sq + W * p) = ss[p];
}

// lanes: the chunk's inputs in use; the vectors past them are skipped.
void PredictChunkFour(const BatchChunkArgs& a, const double* qz, double* kr,
                      double* mean_sum, double* sum_sq, int lanes) {
  if (lanes <= 4) return PredictChunkOf<4, 1>(a, qz, kr, mean_sum, sum_sq);
  if (lanes <= 8) return PredictChunkOf<4, 2>(a, qz, kr, mean_sum, sum_sq);
  PredictChunkOf<4, 4>(a, qz, kr, mean_sum, sum_sq);
}

#if RISKMPC_HAVE_AVX512_TARGET
RISKMPC_AVX512_TARGET void PredictChunkEight(const BatchChunkArgs& a,
                                             const double* qz, double* kr,
                                             double* mean_sum, double* sum_sq,
                                             int lanes) {
  if (lanes <= 8) return PredictChunkOf<8, 1>(a, qz, kr, mean_sum, sum_sq);
  PredictChunkOf<8, 2>(a, qz, kr, mean_sum, sum_sq);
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
                  double* mean_sum, double* sum_sq, BatchIsa isa, int lanes) {
#if RISKMPC_HAVE_AVX512_TARGET
  if (isa == BatchIsa::kEightLanes) {
    PredictChunkEight(args, qz, kr, mean_sum, sum_sq, lanes);
    return;
  }
#endif
  PredictChunkFour(args, qz, kr, mean_sum, sum_sq, lanes);
}

}  // namespace internal
}  // namespace riskmpc
