#include <algorithm>
#include <array>

#include "batch_internal.h"
#include "rbf_internal.h"

#if defined(__AVX2__) || RISKMPC_HAVE_AVX512_TARGET
#include <immintrin.h>
#endif

namespace riskmpc {
namespace internal {
namespace {

// Constants of the batch's exponentials (KernelExpFour, KernelExpEight)
// with a table of T = 2^kTableBits values 2^(j/T), for x = |q - p|^2 and
// y = -x / 2: kd = x kScale + kShift holds n = round(T y / ln 2) in its low
// mantissa bits, s = x + n kLn2Hi + n kLn2Lo = -2 (y - n ln 2 / T) (Cody and
// Waite, n kLn2Hi exact for |n| < 2^21), and e^(y - n ln 2 / T) is the
// polynomial in s with coefficients b[kDegree - k] = (-1/2)^k / k!
// (Horner's order), powers of two times 1/k!.
template <int kTableBits, int kDegree>
struct HalvedExp {
  static constexpr double kTable = 1 << kTableBits;
  static constexpr double kScale = -0.5 * kTable * 1.4426950408889634;
  static constexpr double kShift = 6755399441055744.0;  // 1.5 * 2^52
  static constexpr double kLn2Hi = 2.0 / kTable * 6.93147180369123816490e-01;
  static constexpr double kLn2Lo = 2.0 / kTable * 1.90821492927058770002e-10;
  static constexpr std::array<double, kDegree + 1> Coefficients() {
    std::array<double, kDegree + 1> c{};
    double factorial = 1.0, half = 1.0;
    for (int k = 0; k <= kDegree; ++k) {
      if (k > 0) {
        factorial *= k;
        half *= -0.5;
      }
      c[kDegree - k] = half / factorial;
    }
    return c;
  }
};

#if defined(__AVX2__)
#define RISKMPC_BATCH_FOUR_TABLE 1
// v_a <- sf2 exp(-v_a / 2) for the squared distances v_a >= 0 of the P
// vectors, exactly 0 past kFarSquared: the batch's kernel values on four
// lanes. Against ExpRangeMany it issues fewer multiply-adds, which bound the
// batch:
// - it takes x = |q - p|^2 itself and works with s = -2 r instead of r: the
//   kernel's -1/2 goes into the constants (the coefficient of s^k is
//   (-1/2)^k / k!, a power of two times 1/k!, no extra rounding), and s =
//   x + n ln2 / 2 comes out of the same two Cody and Waite multiply-adds;
// - n = round(4 y / ln 2) for y = -x / 2, and 2^(n/4) = 2^m 2^(j/4) with
//   j = n mod 4 from a table of four (two in-lane permutations and a blend:
//   AVX2 permutes four doubles across lanes only by a constant), so
//   |r| <= ln 2 / 8 and degree 9 (truncation below 7e-18) instead of 13;
// - the table holds sf2 2^(j/4) (t01, t23: see KernelFour), so the signal
//   variance costs no multiply of its own.
template <int P>
RISKMPC_INLINE void KernelExpFour(Double4* v, const Double4& t01,
                                  const Double4& t23) {
  constexpr int kDegree = 9;
  typedef HalvedExp<2, kDegree> C;
  constexpr double kScale = C::kScale, kShift = C::kShift;
  constexpr double kLn2Hi = C::kLn2Hi, kLn2Lo = C::kLn2Lo;
  constexpr std::array<double, kDegree + 1> b = C::Coefficients();
  Bits4 keep[P];
  Double4 kd[P], sr[P], e[P];
#pragma GCC unroll 8
  for (int a = 0; a < P; ++a) {
    Double4 x = v[a];
    keep[a] = (Bits4)(x <= kFarSquared);
    x = x <= kFarSquared ? x : kFarSquared;
    kd[a] = x * kScale + kShift;  // n in the low mantissa bits
    const Double4 n = kd[a] - kShift;
    sr[a] = x + n * kLn2Hi;
    sr[a] = sr[a] + n * kLn2Lo;
    e[a] = sr[a] * b[0] + b[1];
  }
#pragma GCC unroll 10
  for (int k = 2; k <= kDegree; ++k) {
#pragma GCC unroll 8
    for (int a = 0; a < P; ++a) e[a] = e[a] * sr[a] + b[k];
  }
#pragma GCC unroll 8
  for (int a = 0; a < P; ++a) {
    const Bits4 bits = (Bits4)kd[a];
    // vpermilpd picks by bit 1 of each control, blendv by the sign bit.
    const __m256i pick = (__m256i)(bits << 1);
    const __m256d lo = _mm256_permutevar_pd((__m256d)t01, pick);
    const __m256d hi = _mm256_permutevar_pd((__m256d)t23, pick);
    const Double4 t = (Double4)_mm256_blendv_pd(lo, hi, (__m256d)(bits << 62));
    // 2^m into the exponent field, m = floor(n / 4) from kd's bits (see
    // KernelFour for why the sum stays a normal number).
    const Double4 scale = (Double4)((Bits4)t + ((bits >> 2) << 52));
    v[a] = (Double4)((Bits4)(e[a] * scale) & keep[a]);
  }
}

// Squared distances for rows i0 .. i0 + R - 1 of the chunk's first P
// vectors into kr, each input vector loaded once for all R rows. The same
// loop as DistanceSums; one helper for both, r2 passed by
// reference, made the batch 6 % slower (mean alone at B = 100 8.3 against
// 7.5 us, 11 alternations), so the loop stands twice.
template <int P, int R>
RISKMPC_INLINE void DistanceRowsFour(const BatchChunkArgs& a, const double* qz,
                                     int i0, double* kr) {
  Double4 r2[R][P] = {};
  for (int j = 0; j < a.d; ++j) {
    Double4 q[P];
#pragma GCC unroll 4
    for (int p = 0; p < P; ++p) q[p] = *FourAt(qz + j * kBatchLanes + 4 * p);
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r) {
      const double pij = a.points[j * a.pld + i0 + r];
#pragma GCC unroll 4
      for (int p = 0; p < P; ++p) {
        const Double4 diff = q[p] - pij;
        r2[r][p] += diff * diff;
      }
    }
  }
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r) {
#pragma GCC unroll 4
    for (int p = 0; p < P; ++p) {
      *FourAt(kr + (i0 + r) * kBatchLanes + 4 * p) = r2[r][p];
    }
  }
}

// The kernel rows of a chunk on four lanes: first the squared distances of
// every row into kr, then their kernel values four vectors at a time, whose
// polynomial chains interleave. In a pass of their own the chains have the
// registers to themselves. Not inlined: in one function with the
// substitution, GCC's register allocation for the one part changed with
// the other, once to storing every loaded v_j of the substitution again
// (1.3 times the batch's time).
template <int P>
__attribute__((noinline)) void KernelFour(const BatchChunkArgs& a,
                                          const double* qz, double* kr) {
  constexpr int kRows = 8 / P;
  const int whole_rows = a.n - a.n % kRows;
  for (int i = 0; i < whole_rows; i += kRows) {
    DistanceRowsFour<P, kRows>(a, qz, i, kr);
  }
  for (int i = whole_rows; i < a.n; ++i) DistanceRowsFour<P, 1>(a, qz, i, kr);
  // The table's entries times sf2, when 2^m sf2 2^(j/4) is a normal number
  // for every m the range allows (m >= -866: sf2 >= 2^-150); otherwise the
  // bare table and a multiply after.
  const bool folded = a.sf2 >= 0x1p-150 && a.sf2 <= 0x1p1000;
  const double f = folded ? a.sf2 : 1.0;
  const Double4 t01 =
      Double4{1.0, 1.1892071150027210667, 1.0, 1.1892071150027210667} *
      f;  // 2^0, 2^(1/4)
  const Double4 t23 = Double4{1.4142135623730950488, 1.6817928305074290861,
                              1.4142135623730950488, 1.6817928305074290861} *
                      f;  // 2^(1/2), 2^(3/4)
  const double after = folded ? 1.0 : a.sf2;
  constexpr int kGroupRows = 4 / P > 0 ? 4 / P : 1;
  for (int i = 0; i < a.n; i += kGroupRows) {
    const int rows = std::min(kGroupRows, a.n - i);
    Double4 e[kGroupRows * P];
    if (rows == kGroupRows) {
#pragma GCC unroll 4
      for (int v = 0; v < kGroupRows * P; ++v) {
        e[v] = *FourAt(kr + (i + v / P) * kBatchLanes + 4 * (v % P));
      }
      KernelExpFour<kGroupRows * P>(e, t01, t23);
    } else {
      // The last rows one at a time.
      for (int r = 0; r < rows; ++r) {
#pragma GCC unroll 4
        for (int p = 0; p < P; ++p) {
          e[r * P + p] = *FourAt(kr + (i + r) * kBatchLanes + 4 * p);
        }
        KernelExpFour<P>(e + r * P, t01, t23);
      }
    }
    for (int v = 0; v < rows * P; ++v) {
      *FourAt(kr + (i + v / P) * kBatchLanes + 4 * (v % P)) =
          folded ? e[v] : e[v] * after;
    }
  }
}
#else
#define RISKMPC_BATCH_FOUR_TABLE 0
#endif

// Squared distances of rows i0 .. i0 + R - 1 to the first P vectors of W
// lanes of the chunk, each input vector loaded once for all R rows.
template <int W, int P, int R>
RISKMPC_INLINE void DistanceSums(const BatchChunkArgs& a, const double* qz,
                                 int i0, typename Lanes<W>::V (&r2)[R][P]) {
  typedef typename Lanes<W>::V V;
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
}

// Kernel rows i0 .. i0 + R - 1 for the first P vectors of four lanes where
// the build has no AVX2 (otherwise KernelFour): their R x P exponentials
// are independent, so they overlap in the pipeline (one row's polynomial
// alone would leave the FMA units idle).
template <int W, int P, int R>
RISKMPC_INLINE void KernelRows(const BatchChunkArgs& a, const double* qz,
                               int i0, double* kr) {
  typedef typename Lanes<W>::V V;
  typedef typename Lanes<W>::B B;
  V r2[R][P] = {};
  DistanceSums<W, P, R>(a, qz, i0, r2);
  for (int r = 0; r < R; ++r) {
    for (int p = 0; p < P; ++p) r2[r][p] *= -0.5;
  }
  // Interleaved exponentials, four at a time in sixteen registers (eight
  // would spill).
  V* flat = &r2[0][0];
  constexpr int kCount = R * P;
  constexpr int kGroup = kCount < 4 ? kCount : 4;
  constexpr int kWhole = kCount - kCount % kGroup;
  for (int e = 0; e < kWhole; e += kGroup) {
    ExpKernelRangeMany<V, B, kGroup, kInOneRegister<W>>(flat + e);
  }
  if constexpr (kWhole < kCount) {
    ExpKernelRangeMany<V, B, kCount - kWhole, kInOneRegister<W>>(flat + kWhole);
  }
  for (int r = 0; r < R; ++r) {
    for (int p = 0; p < P; ++p) {
      *Lanes<W>::At(kr + (i0 + r) * kBatchLanes + W * p) = a.sf2 * r2[r][p];
    }
  }
}

#if RISKMPC_HAVE_AVX512_TARGET
// v_a <- t exp(-v_a / 2) for the squared distances v_a >= 0 of the P
// vectors of eight lanes, exactly 0 past kFarSquared, with t = sf2 folded
// into the table (see KernelEight): the batch's kernel values on eight
// lanes. The method of KernelExpFour with a table of sixteen, 2^(j/16) for
// j = n mod 16 and n = round(16 y / ln 2), y = -x / 2, read by one
// two-register permutation, so |r| <= ln 2 / 32 and degree 7 (truncation
// below 2e-18). In AVX-512's mask registers the range test costs neither a
// vector register nor a logical and: the last multiply zeroes the lanes
// past the cutoff. The range reduction repeats KernelExpFour's: as one
// inlined helper for both it gave the same values, but the chunk took 1 to
// 1.5 % longer on both widths (the registers were allocated differently).
template <int P>
RISKMPC_AVX512_TARGET RISKMPC_INLINE void KernelExpEight(Double8* v,
                                                         __m512d low,
                                                         __m512d high) {
  constexpr int kDegree = 7;
  typedef HalvedExp<4, kDegree> C;
  constexpr double kScale = C::kScale, kShift = C::kShift;
  constexpr double kLn2Hi = C::kLn2Hi, kLn2Lo = C::kLn2Lo;
  constexpr std::array<double, kDegree + 1> b = C::Coefficients();
  // Generic vectors but for the mask registers and the permutation: GCC 12
  // warns on its own AVX-512 headers' shifts and minimum.
  __mmask8 keep[P];
  Double8 kd[P], s[P], e[P];
#pragma GCC unroll 8
  for (int a = 0; a < P; ++a) {
    Double8 x = v[a];
    keep[a] =
        _mm512_cmp_pd_mask((__m512d)x, _mm512_set1_pd(kFarSquared), _CMP_LE_OQ);
    x = x <= kFarSquared ? x : kFarSquared;
    kd[a] = x * kScale + kShift;  // n in the low mantissa bits
    const Double8 n = kd[a] - kShift;
    s[a] = x + n * kLn2Hi;
    s[a] = s[a] + n * kLn2Lo;
    e[a] = s[a] * b[0] + b[1];
  }
#pragma GCC unroll 8
  for (int k = 2; k <= kDegree; ++k) {
#pragma GCC unroll 8
    for (int a = 0; a < P; ++a) {
      e[a] = e[a] * s[a] + b[k];
    }
    // In step, as ExpRangeMany's chains: else GCC emits them one by one.
#pragma GCC unroll 8
    for (int a = 0; a < P; ++a) RISKMPC_KEEP_ORDER(e[a]);
  }
#pragma GCC unroll 8
  for (int a = 0; a < P; ++a) {
    // The permutation reads the index's low four bits: j = n mod 16 from
    // kd's mantissa. 2^m, m = floor(n / 16), into the exponent field (see
    // KernelFour for why the sum stays a normal number).
    const Bits8 bits = (Bits8)kd[a];
    const Double8 t = (Double8)_mm512_permutex2var_pd(low, (__m512i)bits, high);
    const Double8 scale = (Double8)((Bits8)t + ((bits >> 4) << 52));
    v[a] = (Double8)_mm512_maskz_mul_pd(keep[a], (__m512d)e[a], (__m512d)scale);
  }
}

// Kernel rows i0 .. i0 + R - 1 of the chunk's first P vectors of eight
// lanes: distances, then their R x P exponentials interleaved.
template <int P, int R>
RISKMPC_AVX512_TARGET RISKMPC_INLINE void KernelRowsEight(
    const BatchChunkArgs& a, const double* qz, int i0, __m512d low,
    __m512d high, double after, double* kr) {
  Double8 r2[R][P] = {};
  DistanceSums<8, P, R>(a, qz, i0, r2);
  KernelExpEight<R * P>(&r2[0][0], low, high);
  for (int r = 0; r < R; ++r) {
    for (int p = 0; p < P; ++p) {
      *Lanes<8>::At(kr + (i0 + r) * kBatchLanes + 8 * p) =
          after == 1.0 ? r2[r][p] : r2[r][p] * after;
    }
  }
}

// The last rem < R kernel rows as one block.
template <int P, int R>
RISKMPC_AVX512_TARGET RISKMPC_INLINE void LastKernelRowsEight(
    const BatchChunkArgs& a, const double* qz, int i0, int rem, __m512d low,
    __m512d high, double after, double* kr) {
  if constexpr (R > 0) {
    if (rem != R) {
      return LastKernelRowsEight<P, R - 1>(a, qz, i0, rem, low, high, after,
                                           kr);
    }
    KernelRowsEight<P, R>(a, qz, i0, low, high, after, kr);
  }
}

// The kernel rows of a chunk on eight lanes, eight vectors' exponentials at
// a time (in AVX-512's thirty-two registers). Not inlined, as KernelFour.
template <int P>
RISKMPC_AVX512_TARGET __attribute__((noinline)) void KernelEight(
    const BatchChunkArgs& a, const double* qz, double* kr) {
  constexpr int kRows = 8 / P;
  // sf2 in the table where 2^m sf2 2^(j/16) is a normal number for every m
  // the range allows (as KernelFour).
  const bool folded = a.sf2 >= 0x1p-150 && a.sf2 <= 0x1p1000;
  const double f = folded ? a.sf2 : 1.0;
  const double after = folded ? 1.0 : a.sf2;
  const Double8 low = Double8{1.0,
                              1.0442737824274138,
                              1.0905077326652577,
                              1.1387886347566916,
                              1.189207115002721,
                              1.241857812073484,
                              1.2968395546510096,
                              1.3542555469368927} *
                      f;  // 2^(j/16), j = 0 .. 7
  const Double8 high =
      Double8{1.4142135623730951, 1.4768261459394993, 1.5422108254079407,
              1.6104903319492543, 1.681792830507429,  1.7562521603732995,
              1.8340080864093424, 1.9152065613971474} *
      f;  // j = 8 .. 15
  const int blocked = a.n - a.n % kRows;
  for (int i = 0; i < blocked; i += kRows) {
    KernelRowsEight<P, kRows>(a, qz, i, (__m512d)low, (__m512d)high, after, kr);
  }
  LastKernelRowsEight<P, kRows - 1>(a, qz, blocked, a.n - blocked, (__m512d)low,
                                    (__m512d)high, after, kr);
}
#endif

// Forward substitution for rows i0 .. i0 + R - 1 of L v = k* (v over k* in
// kr): first the columns j < i0, where every v_j is known and the R x P
// sums are independent (each v_j loaded once for R rows), then the R x R
// diagonal block in order.
template <int W, int P, int R>
RISKMPC_INLINE void SubstituteRows(const BatchChunkArgs& a, int i0, double* kr,
                                   typename Lanes<W>::V* ss) {
  typedef typename Lanes<W>::V V;
  // L(i0 + r, j) = col[j * ld + r]: the factor's lower triangle, whose R
  // entries of a column are adjacent, so one pointer serves all R rows (R
  // row pointers into the mirrored upper triangle took registers the loop
  // needs).
  const double* col = a.factor + i0;
  V acc[R][P];
  for (int r = 0; r < R; ++r) {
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
      const double l = col[j * a.ld + r];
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
      for (int c = 0; c < r; ++c) {
        acc[r][p] -= col[(i0 + c) * a.ld + r] * acc[c][p];
      }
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
  if constexpr (W == 4 && RISKMPC_BATCH_FOUR_TABLE) {
#if RISKMPC_BATCH_FOUR_TABLE
    KernelFour<P>(a, qz, kr);
#endif
  } else if constexpr (W == 8) {
#if RISKMPC_HAVE_AVX512_TARGET
    KernelEight<P>(a, qz, kr);
#endif
  } else {
    const int blocked = n - n % kRows;
    for (int i = 0; i < blocked; i += kRows) {
      KernelRows<W, P, kRows>(a, qz, i, kr);
    }
    LastKernelRows<W, P, kRows - 1>(a, qz, blocked, n - blocked, kr);
  }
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
