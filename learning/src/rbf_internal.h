// Shared pieces of the exact and sparse GPs: the RBF kernel vector, its input
// gradient contracted with weights, scratch memory. Internal to learning/.
#ifndef RISKMPC_LEARNING_SRC_RBF_INTERNAL_H_
#define RISKMPC_LEARNING_SRC_RBF_INTERNAL_H_

#if defined(__FMA__)
#include <immintrin.h>
#endif
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "riskmpc/core/types.h"

namespace riskmpc {
namespace internal {

// Stack scratch for up to kStackPoints points (three vectors), heap beyond.
constexpr int kStackPoints = 1024;
class Scratch {
 public:
  Scratch(int n, int vectors) : n_(n) {
    if (!OnStack(n, vectors)) heap_.resize(n * vectors);
    data_ = heap_.empty() ? stack_ : heap_.data();
  }
  // Whether Scratch(n, vectors) keeps to the stack (does not allocate).
  static bool OnStack(int n, int vectors) {
    return n * vectors <= kStackBuffer;
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  double* vec(int i) { return data_ + i * n_; }

 private:
  static constexpr int kStackBuffer = 3 * kStackPoints;
  double stack_[kStackBuffer];
  std::vector<double> heap_;
  double* data_;
  int n_;
};

// Squared scaled distance beyond which the RBF kernel counts as zero.
constexpr double kFarSquared = 1200.0;

// Four doubles in the vector registers (one AVX register, two SSE2 ones).
typedef double Double4 __attribute__((vector_size(32)));
typedef std::uint64_t Bits4 __attribute__((vector_size(32)));
// The same at any double's address, and allowed to alias doubles: four
// doubles of an array seen as one vector (an unaligned load or store).
typedef double UnalignedDouble4
    __attribute__((vector_size(32), aligned(8), may_alias));
// A pointer, not a reference: clang (14) drops the typedef's alignment from
// a reference to it and emits aligned loads, which fault on these addresses.
inline const UnalignedDouble4* FourAt(const double* p) {
  return reinterpret_cast<const UnalignedDouble4*>(p);
}
inline UnalignedDouble4* FourAt(double* p) {
  return reinterpret_cast<UnalignedDouble4*>(p);
}
// Lanes i0 .. i3 of a and b side by side (0-3 from a, 4-7 from b).
#if defined(__clang__)
#define RISKMPC_SHUFFLE4(a, b, i0, i1, i2, i3) \
  __builtin_shufflevector(a, b, i0, i1, i2, i3)
#else
#define RISKMPC_SHUFFLE4(a, b, i0, i1, i2, i3) \
  __builtin_shuffle(a, b, Bits4{i0, i1, i2, i3})
#endif

// Functions with target("avx512f") variants: GCC or Clang on x86-64.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define RISKMPC_HAVE_AVX512_TARGET 1
#define RISKMPC_AVX512_TARGET __attribute__((target("avx512f,avx2,fma")))
#else
#define RISKMPC_HAVE_AVX512_TARGET 0
#define RISKMPC_AVX512_TARGET
#endif
// Forced inlining, so that a helper is compiled for its caller's target.
#define RISKMPC_INLINE inline __attribute__((always_inline))

// An empty asm that takes x in a vector register and gives it back: GCC
// then neither folds the load of x into its uses nor moves the statement
// (the volatile form) across the others. Clang checks an asm operand's size
// against the function's own target, which for these always-inlined helpers
// is the baseline, not the AVX-512 of their callers; its builds go without
// the hints (same values, only the schedule is the compiler's).
#if defined(__clang__)
#define RISKMPC_PIN_REGISTER(x) static_cast<void>(x)
#define RISKMPC_KEEP_ORDER(x) static_cast<void>(x)
#else
#define RISKMPC_PIN_REGISTER(x) asm("" : "+v"(x))
#define RISKMPC_KEEP_ORDER(x) asm volatile("" : "+v"(x))
#endif

// The squares of a kernel distance, rounded before they are summed: the
// barrier keeps the compiler from fusing the product into the sum. Whether
// GCC fuses depends on the vector width and the tuning (for Zen it keeps
// four-lane reduction chains unfused, but not eight-lane ones), and every
// kernel path (four or eight lanes, batch or not) must give the same
// values.
template <typename V>
RISKMPC_INLINE void AddSquare(const V& v, V* sum) {
#if defined(__has_builtin)
#if __has_builtin(__builtin_assoc_barrier)
  *sum += __builtin_assoc_barrier(v * v);
  return;
#endif
#endif
  *sum += v * v;
}

// acc += a * b, the product rounded before the sum (never fused). Without
// the barrier (clang 14), a statement of its own: clang fuses only within
// an expression.
template <typename V>
RISKMPC_INLINE void AddRoundedProduct(const V& a, const V& b, V* acc) {
#if defined(__has_builtin)
#if __has_builtin(__builtin_assoc_barrier)
  *acc += __builtin_assoc_barrier(a * b);
  return;
#endif
#endif
  const V product = a * b;
  *acc += product;
}

// acc += a * b in one rounding where the build has FMA (otherwise in two,
// as every multiply-add of such a build).
RISKMPC_INLINE void AddFusedProduct(const Double4& a, const Double4& b,
                                    Double4* acc) {
#if defined(__FMA__)
  *acc = (Double4)_mm256_fmadd_pd((__m256d)a, (__m256d)b, (__m256d)*acc);
#else
  *acc += a * b;
#endif
}

// a * b + c, fused where the build has FMA.
RISKMPC_INLINE double FusedMultiplyAdd(double a, double b, double c) {
#if defined(__FMA__)
  return std::fma(a, b, c);
#else
  return a * b + c;
#endif
}

// Whether a Double4 fits one register of this translation unit's target
// (an empty asm can then pin it without a trip through memory).
#if defined(__AVX__)
constexpr bool kFourLanesInOneRegister = true;
#else
constexpr bool kFourLanesInOneRegister = false;
#endif

// Eight doubles, for functions compiled for AVX-512 (see Avx512Available).
typedef double Double8 __attribute__((vector_size(64)));
typedef std::uint64_t Bits8 __attribute__((vector_size(64)));
typedef double UnalignedDouble8
    __attribute__((vector_size(64), aligned(8), may_alias));

// W doubles: V in registers, B its bits; *At(p) the W doubles from p, at
// any double's address (a pointer, as FourAt). (Not template arguments: those
// would lose the unaligned attribute.)
template <int W>
struct Lanes;
template <>
struct Lanes<4> {
  typedef Double4 V;
  typedef Bits4 B;
  static RISKMPC_INLINE const UnalignedDouble4* At(const double* p) {
    return FourAt(p);
  }
  static RISKMPC_INLINE UnalignedDouble4* At(double* p) { return FourAt(p); }
};
template <>
struct Lanes<8> {
  typedef Double8 V;
  typedef Bits8 B;
  static RISKMPC_INLINE const UnalignedDouble8* At(const double* p) {
    return reinterpret_cast<const UnalignedDouble8*>(p);
  }
  static RISKMPC_INLINE UnalignedDouble8* At(double* p) {
    return reinterpret_cast<UnalignedDouble8*>(p);
  }
};

// Whether a vector of W doubles fits one register where it is used (Double8
// only in AVX-512 functions), so that an empty asm can pin it.
template <int W>
constexpr bool kInOneRegister = W == 8 || kFourLanesInOneRegister;

// Whether the running CPU has AVX-512F and this build can use it (GCC or
// Clang on x86-64): the kernels with eight-lane variants check it once.
bool Avx512Available();

// 1/k! for k = degree down to 2.
template <int kDegree>
constexpr std::array<double, kDegree - 1> InverseFactorials() {
  std::array<double, kDegree - 1> c{};
  double factorial = 1.0;  // exact up to 22!
  for (int k = 2; k <= kDegree; ++k) {
    factorial *= k;
    c[kDegree - k] = 1.0 / factorial;
  }
  return c;
}

// v_a <- exp(v_a) for every lane a of the P vectors v[0..P-1], for v_a in
// [-kFarSquared / 2, 0], and exactly 0 below that range (the kernel's far
// cutoff: there the kernel is below 3e-261 sf2, and the exact value would
// soon be subnormal, whose arithmetic runs about a hundred times slower).
// Why not Eigen's exp: it serves the whole double range (a rational
// approximation with a division, a general ldexp) and took about 1.6 times
// as long; in this range 2^n is a normal number built from its exponent
// bits.
//
// Method: n = round(x / ln 2), r = x - n ln 2 in two parts (Cody and Waite:
// ln2_hi has 21 trailing zero bits, so n ln2_hi is exact for |n| < 2^21),
// e^r by its Taylor polynomial of degree 13 (truncation below 5e-18 for
// |r| <= ln2 / 2), times 2^n (added to the exponent field); within 2 ulp.
// (The batch's exponentials, KernelExpFour and KernelExpEight in
// batch_predict.cc, use tables of 2^(j/T) and lower degrees instead.)
//
// V is a vector of doubles (Double4, or Double8 where the caller is compiled
// for AVX-512) and B the unsigned vector of the same size; always inlined,
// so that it is compiled for the caller's instruction set. Each step is
// applied to all P vectors in turn, so their polynomial chains are
// interleaved in the instruction stream: one chain after the other, the
// out-of-order window filled with the waiting steps of one or two chains
// and the FMA units idled. Every lane sees the same operations whatever P,
// so the values do not depend on it. kKeepOrder: V fits one register
// (Double8 in an AVX-512 function, Double4 where kFourLanesInOneRegister).
template <typename V, typename B, int P, bool kKeepOrder>
RISKMPC_INLINE void ExpRangeMany(V* v) {
  constexpr double kLog2e = 1.4426950408889634;
  constexpr double kShift = 6755399441055744.0;  // 1.5 * 2^52
  constexpr double kLn2Hi = 6.93147180369123816490e-01;
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  constexpr double kLowest = -0.5 * kFarSquared;
  constexpr int kDegree = 13;
  constexpr std::array<double, kDegree - 1> c = InverseFactorials<kDegree>();
  B keep[P];
  V kd[P], r[P], p[P];
#pragma GCC unroll 16
  for (int a = 0; a < P; ++a) {
    V x = v[a];
    keep[a] = (B)(x >= kLowest);
    x = x >= kLowest ? x : kLowest;
    // kd holds n in its low mantissa bits: adding 1.5 * 2^52 rounds to an
    // integer.
    kd[a] = x * kLog2e + kShift;
    const V n = kd[a] - kShift;
    r[a] = x - n * kLn2Hi;
    r[a] = r[a] - n * kLn2Lo;
    p[a] = r[a] * c[0] + c[1];
  }
#pragma GCC unroll 16
  for (int k = 2; k < kDegree - 1; ++k) {
#pragma GCC unroll 16
    for (int a = 0; a < P; ++a) p[a] = p[a] * r[a] + c[k];
    // Volatile empty asms keep their order: without them GCC emits the
    // chains one after the other again.
    if (kKeepOrder) {
#pragma GCC unroll 16
      for (int a = 0; a < P; ++a) RISKMPC_KEEP_ORDER(p[a]);
    }
  }
#pragma GCC unroll 16
  for (int a = 0; a < P; ++a) {
    p[a] = p[a] * r[a] + 1.0;
    p[a] = p[a] * r[a] + 1.0;
    // 2^n from the exponent field: the low 12 bits of kd's mantissa are
    // those of n, and n + 1023 is in [157, 1023].
    const B scale = ((B)kd[a] << 52) + (B{} + (std::uint64_t{1023} << 52));
    v[a] = (V)((B)(p[a] * (V)scale) & keep[a]);
  }
}

// The kernel vector's exponential (see ExpRangeMany).
template <typename V, typename B, int P, bool kKeepOrder>
RISKMPC_INLINE void ExpKernelRangeMany(V* v) {
  ExpRangeMany<V, B, P, kKeepOrder>(v);
}

// One vector. By reference, not by value: a vector argument's ABI differs
// with and without AVX.
template <typename V, typename B>
RISKMPC_INLINE void ExpKernelRangeOf(V& v) {
  ExpKernelRangeMany<V, B, 1, false>(&v);
}
inline void ExpKernelRange(Double4& v) { ExpKernelRangeOf<Double4, Bits4>(v); }

// Rows of storage for n points such that the kernel's last block of four
// reads inside it (see RbfVector).
inline int PaddedRows(int n) { return (n + 3) & ~3; }

// The halved negative squared distances -0.5 ||q - P_i||^2 of the P
// packets of W points from row i of the storage p (leading dimension ld).
template <int W, int P>
RISKMPC_INLINE void RbfDistances(const double* q, const double* p,
                                 Eigen::Index ld, int d, int i,
                                 typename Lanes<W>::V* r2) {
  typedef typename Lanes<W>::V V;
#pragma GCC unroll 8
  for (int a = 0; a < P; ++a) r2[a] = V{};
  for (int j = 0; j < d; ++j) {
#pragma GCC unroll 8
    for (int a = 0; a < P; ++a) {
      const V v = *Lanes<W>::At(p + j * ld + i + W * a) - q[j];
      AddSquare(v, &r2[a]);
    }
  }
#pragma GCC unroll 8
  for (int a = 0; a < P; ++a) r2[a] *= -0.5;
}

// k_i for the P * W points from row i (all of them rows of the storage p,
// leading dimension ld): the distances of P packets of W points, then
// their exponentials interleaved.
template <int W, int P>
RISKMPC_INLINE void RbfPackets(const double* q, const double* p,
                               Eigen::Index ld, int d, int i, double sf2,
                               double* k) {
  typedef typename Lanes<W>::V V;
  V r2[P];
  RbfDistances<W, P>(q, p, ld, d, i, r2);
  ExpKernelRangeMany<V, typename Lanes<W>::B, P, kInOneRegister<W>>(r2);
#pragma GCC unroll 8
  for (int a = 0; a < P; ++a) *Lanes<W>::At(k + i + W * a) = r2[a] * sf2;
}

// The kernel entries from point i0 on (i0 a multiple of four): whole
// packets of four, then the last n % 4 as RbfVector says. The common end of
// every kernel vector path; always inlined, so compiled for the caller's
// target.
RISKMPC_INLINE void RbfVectorFourFrom(const double* q, const Matrix& points,
                                      int n, int i0, double sf2, double* k) {
  const int d = static_cast<int>(points.cols());
  const double* p = points.data();
  const Eigen::Index ld = points.rows();
  const int blocked = n & ~3;
  const int tail = n - blocked;
  for (int i = i0; i < blocked; i += 4) {
    RbfPackets<4, 1>(q, p, ld, d, i, sf2, k);
  }
  if (tail == 0) return;
  // One vector load per column where the rows are padded, else assembled.
  const bool padded = ld >= blocked + 4;
  Double4 r2 = {0.0, 0.0, 0.0, 0.0};
  for (int j = 0; j < d; ++j) {
    Double4 v = {0.0, 0.0, 0.0, 0.0};
    if (padded) {
      v = *FourAt(p + j * ld + blocked) - q[j];
    } else {
      for (int a = 0; a < tail; ++a) v[a] = p[j * ld + blocked + a] - q[j];
    }
    AddSquare(v, &r2);
  }
  r2 *= -0.5;
  ExpKernelRangeOf<Double4, Bits4>(r2);
  for (int a = 0; a < tail; ++a) k[blocked + a] = r2[a] * sf2;
}

// k from row i on: sf2 times the exponentials of the P packets r2 (of which
// the last has `valid_last` points that are kept).
template <int P>
RISKMPC_INLINE void RbfFourExponentials(Double4* r2, double sf2, int i,
                                        int valid_last, double* k) {
  ExpKernelRangeMany<Double4, Bits4, P, kFourLanesInOneRegister>(r2);
#pragma GCC unroll 8
  for (int a = 0; a + 1 < P; ++a) *FourAt(k + i + 4 * a) = r2[a] * sf2;
  const Double4 last = r2[P - 1] * sf2;
  if (valid_last == 4) {
    *FourAt(k + i + 4 * (P - 1)) = last;
  } else {
    for (int a = 0; a < valid_last; ++a) k[i + 4 * (P - 1) + a] = last[a];
  }
}

// The number of packets whose exponentials are interleaved, and the most
// the last group can take (it takes the rest: one to kFourGroup + 1).
inline constexpr int kFourGroup = 6;
inline constexpr int kMaxFourGroup = kFourGroup + 1;

// RbfDistances and RbfFourExponentials for `count` packets (1 to
// kMaxFourGroup): compile-time group sizes for a run-time count.
template <int P = kMaxFourGroup>
RISKMPC_INLINE void RbfFourDistancesOf(int count, const double* q,
                                       const double* p, Eigen::Index ld, int d,
                                       int i, Double4* r2) {
  if constexpr (P > 1) {
    if (count < P) {
      RbfFourDistancesOf<P - 1>(count, q, p, ld, d, i, r2);
      return;
    }
  }
  RbfDistances<4, P>(q, p, ld, d, i, r2);
}
template <int P = kMaxFourGroup>
RISKMPC_INLINE void RbfFourExponentialsOf(int count, Double4* r2, double sf2,
                                          int i, int valid_last, double* k) {
  if constexpr (P > 1) {
    if (count < P) {
      RbfFourExponentialsOf<P - 1>(count, r2, sf2, i, valid_last, k);
      return;
    }
  }
  RbfFourExponentials<P>(r2, sf2, i, valid_last, k);
}

// k_i = sf2 exp(-0.5 ||q - P_i||^2), with P (rows >= n, d columns: point i
// is row i) and q already divided by the lengthscales. Four points at a
// time, each packet's squared distance summed in a register over the d
// columns, then its exponential. Explicit blocks, not Eigen expressions: on
// a dynamic-size map Eigen computes an unaligned head and the tail one entry
// at a time in every pass. When P has PaddedRows(n) rows, the last n % 4
// points are one more packet whose extra lanes are computed and dropped
// (rows beyond n must hold finite values); otherwise they are assembled one
// entry at a time, which stalls on the narrow stores.
//
// The packets go in groups of kFourGroup, the last group taking what is
// left (one to kMaxFourGroup packets, so no packet's exponential runs
// alone), and the distances of the next group are issued before the
// exponentials of this one. An exponential is a chain of about twenty
// dependent steps; group after group, each group's chains waited for its
// distances, and a last lone packet's chain ran by itself (in groups of
// four with the tail alone, M = 50 took 1.2 to 1.4 times as long). Every
// lane sees the same operations whatever the grouping, so the values do
// not depend on it.
inline void RbfVector(const double* q, const Matrix& points, int n, double sf2,
                      double* k) {
  const int d = static_cast<int>(points.cols());
  const double* p = points.data();
  const Eigen::Index ld = points.rows();
  const int blocked = n & ~3;
  const bool padded = ld >= blocked + 4;
  const int packets = padded ? (n + 3) / 4 : blocked / 4;
  const int valid_last = padded ? n - 4 * (packets - 1) : 4;
  if (packets > 0) {
    int full = packets / kFourGroup;
    int last = packets - kFourGroup * full;
    if (last <= 1 && full > 0) {
      last += kFourGroup;
      --full;
    }
    constexpr int kStride = 4 * kFourGroup;
    Double4 now[kMaxFourGroup] = {}, next[kMaxFourGroup] = {};
    if (full > 0) {
      RbfDistances<4, kFourGroup>(q, p, ld, d, 0, now);
    } else {
      RbfFourDistancesOf(last, q, p, ld, d, 0, now);
    }
    for (int g = 0; g < full; ++g) {
      const int i = kStride * (g + 1);
      if (g + 1 < full) {
        RbfDistances<4, kFourGroup>(q, p, ld, d, i, next);
      } else {
        RbfFourDistancesOf(last, q, p, ld, d, i, next);
      }
      RbfFourExponentials<kFourGroup>(now, sf2, kStride * g, 4, k);
#pragma GCC unroll 8
      for (int a = 0; a < kMaxFourGroup; ++a) now[a] = next[a];
    }
    RbfFourExponentialsOf(last, now, sf2, kStride * full, valid_last, k);
  }
  if (!padded && blocked < n) RbfVectorFourFrom(q, points, n, blocked, sf2, k);
}

// RbfVector, eight points at a time where Avx512Available() and the build
// has FMA (rbf_wide.cc says why): the same operations lane by lane, so the
// same values.
void RbfVectorWide(const double* q, const Matrix& points, int n, double sf2,
                   double* k);

// sums[a] = c[a][0] + c[a][1] + ... + c[a][n - 1], added one after the other
// in that order, for kCount arrays at once. A sum in this order is a chain
// of n dependent additions (150 cycles at n = 50); summed together, the
// chains of several arrays overlap.
template <int kCount>
RISKMPC_INLINE void SequentialSumsOf(const double* const* c, int n,
                                     double* sums) {
  double s[kCount] = {};
  for (int i = 0; i < n; ++i) {
#pragma GCC unroll 4
    for (int a = 0; a < kCount; ++a) s[a] += c[a][i];
  }
  for (int a = 0; a < kCount; ++a) sums[a] = s[a];
}

// SequentialSumsOf for count arrays, four at a time.
inline void SequentialSums(const double* const* c, int count, int n,
                           double* sums) {
  for (; count >= 4; count -= 4, c += 4, sums += 4) {
    SequentialSumsOf<4>(c, n, sums);
  }
  if (count == 3) SequentialSumsOf<3>(c, n, sums);
  if (count == 2) SequentialSumsOf<2>(c, n, sums);
  if (count == 1) SequentialSumsOf<1>(c, n, sums);
}

// s_j = sum_i c_i P_ij for the kWidth columns from p (leading dimension
// ld): the rows in packets of four, one sum vector per column, then each
// vector's lanes pairwise and the last n % 4 rows in turn. kWidth is a
// template argument so that the sums stay in registers (with a run-time
// width GCC keeps them in memory, and every step waits for a store).
//
// Which multiply-adds are fused is explicit. GCC's tuning for Zen decides
// it by where a sum lives and how it compiled the loop (a chain in a
// register it leaves unfused, one in memory it fuses), so in the version
// that gave the published closed loops it differed from column to column
// and from loop to loop. This keeps what GCC 12 made of that version: every
// column fused but the first of each eight (RbfGradientWithSumOf takes
// eight at a time), whose products are rounded before they are added;
// except that, in a mean's gradient (kMeanOrder), the first column's
// products are fused too in the packets GCC's twice-unrolled loop took in
// pairs from the start (all but the last one or two). The values no longer
// depend on the compiler's choices.
template <int kWidth, bool kMeanOrder>
RISKMPC_INLINE void WeightedColumnSumsOf(const double* p, Eigen::Index ld,
                                         int n, const double* c, double* s) {
  const int blocked = n & ~3;
  const int packets = blocked / 4;
  const int paired = kMeanOrder && packets > 2 ? 8 * ((packets - 1) / 2) : 0;
  Double4 acc[kWidth] = {};
  int i = 0;
  for (; i < paired; i += 4) {
    const Double4 ci = *FourAt(c + i);
#pragma GCC unroll 8
    for (int j = 0; j < kWidth; ++j) {
      const Double4 pj = *FourAt(p + j * ld + i);  // a value: see FourAt
      AddFusedProduct(pj, ci, &acc[j]);
    }
  }
  for (; i < blocked; i += 4) {
    const Double4 ci = *FourAt(c + i);
    const Double4 p0 = *FourAt(p + i);
    AddRoundedProduct(p0, ci, &acc[0]);
#pragma GCC unroll 8
    for (int j = 1; j < kWidth; ++j) {
      const Double4 pj = *FourAt(p + j * ld + i);
      AddFusedProduct(pj, ci, &acc[j]);
    }
  }
#pragma GCC unroll 8
  for (int j = 0; j < kWidth; ++j) {
    double t = (acc[j][0] + acc[j][1]) + (acc[j][2] + acc[j][3]);
    for (int r = blocked; r < n; ++r) {
      t = FusedMultiplyAdd(p[j * ld + r], c[r], t);
    }
    s[j] = t;
  }
}

// With c_i = w_i k_i and sum_c = SequentialSums of c: g_j = sum_i w_i
// dk_i/dq_j = sum_i c_i P_ij - q_j sum_c. One pass over the points per
// eight dimensions. mean_order: the order of a mean's gradient, not a
// variance's (see WeightedColumnSumsOf).
template <bool kMeanOrder>
RISKMPC_INLINE void RbfGradientWithSumOf(const double* q, const Matrix& points,
                                         int n, const double* c, double sum_c,
                                         double* g) {
  const int d = static_cast<int>(points.cols());
  const double* p = points.data();
  const Eigen::Index ld = points.rows();
  constexpr int kChunk = 8;
  double s[kChunk];
  for (int j0 = 0; j0 < d; j0 += kChunk) {
    const int width = d - j0 < kChunk ? d - j0 : kChunk;
    const double* pj = p + j0 * ld;
    switch (width) {
      case 1:
        WeightedColumnSumsOf<1, kMeanOrder>(pj, ld, n, c, s);
        break;
      case 2:
        WeightedColumnSumsOf<2, kMeanOrder>(pj, ld, n, c, s);
        break;
      case 3:
        WeightedColumnSumsOf<3, kMeanOrder>(pj, ld, n, c, s);
        break;
      case 4:
        WeightedColumnSumsOf<4, kMeanOrder>(pj, ld, n, c, s);
        break;
      case 5:
        WeightedColumnSumsOf<5, kMeanOrder>(pj, ld, n, c, s);
        break;
      case 6:
        WeightedColumnSumsOf<6, kMeanOrder>(pj, ld, n, c, s);
        break;
      case 7:
        WeightedColumnSumsOf<7, kMeanOrder>(pj, ld, n, c, s);
        break;
      default:
        WeightedColumnSumsOf<8, kMeanOrder>(pj, ld, n, c, s);
        break;
    }
    for (int j = 0; j < width; ++j) {
      g[j0 + j] = FusedMultiplyAdd(-q[j0 + j], sum_c, s[j]);
    }
  }
}

inline void RbfGradientWithSum(const double* q, const Matrix& points, int n,
                               const double* c, double sum_c, bool mean_order,
                               double* g) {
  if (mean_order) {
    RbfGradientWithSumOf<true>(q, points, n, c, sum_c, g);
  } else {
    RbfGradientWithSumOf<false>(q, points, n, c, sum_c, g);
  }
}

// RbfGradientWithSum for one array c.
inline void RbfGradient(const double* q, const Matrix& points, int n,
                        const double* c, bool mean_order, double* g) {
  double sum_c;
  SequentialSums(&c, 1, n, &sum_c);
  RbfGradientWithSum(q, points, n, c, sum_c, mean_order, g);
}

inline std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6g", v);
  return buf;
}

// Whether all size values from x are finite, without naming an offender
// (the check of PredictBatch's inputs, once per call). v - v is +0 for a finite
// v and NaN otherwise, so the or of their bits is 0 exactly when all are:
// independent logical ops, where a sum of x * 0 would be one chain of
// dependent adds and Eigen's allFinite branches on every value.
inline bool AllFinite(const double* x, Eigen::Index size) {
  Bits4 acc[4] = {};
  Eigen::Index i = 0;
  for (; i + 16 <= size; i += 16) {
    for (int k = 0; k < 4; ++k) {
      const Double4 v = *FourAt(x + i + 4 * k);
      acc[k] |= (Bits4)(v - v);
    }
  }
  std::uint64_t bits = 0;
  for (; i < size; ++i) {
    const double v = x[i] - x[i];
    std::uint64_t b;
    std::memcpy(&b, &v, sizeof b);
    bits |= b;
  }
  const Bits4 all = acc[0] | acc[1] | acc[2] | acc[3];
  return (bits | all[0] | all[1] | all[2] | all[3]) == 0;
}

// Checks that every entry of A is finite; names the first offender.
inline bool AllFinite(const Matrix& a, const char* name, std::string* error) {
  for (int r = 0; r < a.rows(); ++r) {
    for (int c = 0; c < a.cols(); ++c) {
      if (!std::isfinite(a(r, c))) {
        if (error) {
          *error = std::string(name) + "(" + std::to_string(r) + ", " +
                   std::to_string(c) + ") is " + Num(a(r, c)) +
                   ": all data must be finite";
        }
        return false;
      }
    }
  }
  return true;
}

}  // namespace internal
}  // namespace riskmpc

#endif  // RISKMPC_LEARNING_SRC_RBF_INTERNAL_H_
