#include "batch_internal.h"
#include "rbf_internal.h"

namespace riskmpc {
namespace internal {
namespace {

// Whether a vector of W doubles fits one register where it is used (Double8
// only in the AVX-512 functions below).
template <int W>
constexpr bool kInOneRegister = W == 8 || kFourLanesInOneRegister;

// v_a <- exp(v_a) on eight lanes, for the batch: the kernel vector's
// exponential (ExpKernelRangeMany, same range and cutoff) with a table of
// 2^(j/16) held in two registers. n = round(16 x / ln 2) = 16 m + j, r = x -
// n ln2 / 16 in two parts (the high part has 21 trailing zero bits, and |n|
// < 14000), e^r by its Taylor polynomial of degree 7 (truncation below 2e-18
// for |r| <= ln2 / 32), times 2^(j/16) (a two-register lane permutation)
// times 2^m (added to the exponent field): 11 multiply-adds per vector
// instead of 17, within about 2 ulp (1.96 at most over 32 million random
// arguments). Each step is applied to all P vectors in turn (see
// ExpKernelRangeMany).
template <int P>
RISKMPC_INLINE void ExpBatchEight(Double8* v) {
  typedef Double8 V;
  typedef Bits8 B;
  constexpr double kSixteenLog2e = 16.0 * 1.4426950408889634;
  constexpr double kShift = 6755399441055744.0;  // 1.5 * 2^52
  constexpr double kLn2Hi16 = 6.93147180369123816490e-01 / 16.0;
  constexpr double kLn2Lo16 = 1.90821492927058770002e-10 / 16.0;
  constexpr double kLowest = -0.5 * kFarSquared;
  // 1/k! for k = 7 down to 2.
  constexpr double c[] = {1.0 / 5040.0, 1.0 / 720.0, 1.0 / 120.0,
                          1.0 / 24.0,   1.0 / 6.0,   0.5};
  const V low = {1.0,
                 1.0442737824274138,
                 1.0905077326652577,
                 1.1387886347566916,
                 1.189207115002721,
                 1.241857812073484,
                 1.2968395546510096,
                 1.3542555469368927};
  const V high = {1.4142135623730951, 1.4768261459394993, 1.5422108254079407,
                  1.6104903319492543, 1.681792830507429,  1.7562521603732995,
                  1.8340080864093424, 1.9152065613971474};
  B keep[P];
  V kd[P], r[P], p[P];
#pragma GCC unroll 16
  for (int a = 0; a < P; ++a) {
    V x = v[a];
    keep[a] = (B)(x >= kLowest);
    x = x >= kLowest ? x : kLowest;
    kd[a] = x * kSixteenLog2e + kShift;  // n in the low mantissa bits
    const V n = kd[a] - kShift;
    r[a] = x - n * kLn2Hi16;
    r[a] = r[a] - n * kLn2Lo16;
    p[a] = r[a] * c[0] + c[1];
  }
#pragma GCC unroll 16
  for (int k = 2; k < 6; ++k) {
#pragma GCC unroll 16
    for (int a = 0; a < P; ++a) p[a] = p[a] * r[a] + c[k];
#pragma GCC unroll 16
    for (int a = 0; a < P; ++a) asm volatile("" : "+v"(p[a]));
  }
#pragma GCC unroll 16
  for (int a = 0; a < P; ++a) {
    p[a] = p[a] * r[a] + 1.0;
    p[a] = p[a] * r[a] + 1.0;
    // j = n mod 16 and m = floor(n / 16) from kd's bits; m + 1023 is in
    // [157, 1023], so 2^(j/16) 2^m is 2^(j/16) with m added to its
    // exponent. The permutation reads only the index's low four bits.
    const B bits = (B)kd[a];
    const V t = __builtin_shuffle(low, high, bits);
    const B scaled = (B)t + ((bits >> 4) << 52);
    v[a] = (V)((B)(p[a] * (V)scaled) & keep[a]);
  }
}

// The batch's exponential: the table's on eight lanes, the kernel vector's
// on four (AVX2 has no lane permutation of four doubles by index).
template <int W, typename B, int P>
RISKMPC_INLINE void Exp(typename Lanes<W>::V* v) {
  if constexpr (W == 8) {
    ExpBatchEight<P>(v);
  } else {
    ExpKernelRangeMany<typename Lanes<W>::V, B, P, kInOneRegister<W>>(v);
  }
}

// Kernel rows i0 .. i0 + R - 1 for the first P vectors of W lanes of the
// chunk: their R x P exponentials are independent, so they overlap in the
// pipeline (one row's polynomial alone would leave the FMA units idle).
template <int W, int P, int R>
RISKMPC_INLINE void KernelRows(const BatchChunkArgs& a, const double* qz,
                               int i0, double* kr) {
  typedef typename Lanes<W>::V V;
  typedef typename Lanes<W>::B B;
  V r2[R][P] = {};
  for (int j = 0; j < a.d; ++j) {
    V q[P];
    for (int p = 0; p < P; ++p) {
      q[p] = Lanes<W>::At(qz + j * kBatchLanes + W * p);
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
  for (int e = 0; e < kWhole; e += kGroup) Exp<W, B, kGroup>(flat + e);
  if constexpr (kWhole < kCount) Exp<W, B, kCount - kWhole>(flat + kWhole);
  for (int r = 0; r < R; ++r) {
    for (int p = 0; p < P; ++p) {
      Lanes<W>::At(kr + (i0 + r) * kBatchLanes + W * p) = a.sf2 * r2[r][p];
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
      acc[r][p] = Lanes<W>::At(kr + (i0 + r) * kBatchLanes + W * p);
    }
  }
  for (int j = 0; j < i0; ++j) {
    V x[P];
    for (int p = 0; p < P; ++p) {
      x[p] = Lanes<W>::At(kr + j * kBatchLanes + W * p);
      // Each v_j loaded once: left to itself, GCC folds the load into every
      // row's multiply-add, and the loads, not the FMAs, set the pace.
      if (kInOneRegister<W>) asm("" : "+v"(x[p]));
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
      Lanes<W>::At(kr + (i0 + r) * kBatchLanes + W * p) = acc[r][p];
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
              alpha[i + s] * Lanes<W>::At(kr + (i + s) * kBatchLanes + W * p);
        }
      }
    }
    for (int i = whole; i < n; ++i) {
      for (int p = 0; p < P; ++p) {
        acc[i - whole][p] +=
            alpha[i] * Lanes<W>::At(kr + i * kBatchLanes + W * p);
      }
    }
    for (int p = 0; p < P; ++p) {
      for (int s = 1; s < kSums; ++s) acc[0][p] += acc[s][p];
      Lanes<W>::At(mean_sum + o * kBatchLanes + W * p) = acc[0][p];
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
  for (int p = 0; p < P; ++p) Lanes<W>::At(sum_sq + W * p) = ss[p];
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
