// The kernel's input gradient contracted with weights (RbfGradient and its
// pieces) against a scalar reference that spells out its documented order
// of operations, bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "rbf_internal.h"

namespace riskmpc {
namespace internal {
namespace {

double Fma(double a, double b, double c) {
#if defined(__FMA__)
  return std::fma(a, b, c);
#else
  return a * b + c;
#endif
}

// Rounded product, then the sum (volatile: never fused by the compiler).
double AddRounded(double a, double b, double c) {
  volatile double product = a * b;
  return c + product;
}

// g_j = sum_i c_i P_ij - q_j sum_i c_i in the order rbf_internal.h gives:
// sum_i c_i one after the other; per column, four lane sums over the packets
// of four rows (fused, except for the first column of every eight: rounded,
// or, in a mean's order, fused for the packets taken in pairs), the lanes
// pairwise, the last n % 4 rows fused in turn, and the q_j sum_c term fused.
std::vector<double> Reference(const std::vector<double>& q, const Matrix& p,
                              int n, const std::vector<double>& c,
                              bool mean_order) {
  const int d = static_cast<int>(p.cols());
  double sum_c = 0.0;
  for (int i = 0; i < n; ++i) sum_c += c[i];
  const int blocked = n & ~3, packets = blocked / 4;
  const int paired = mean_order && packets > 2 ? 8 * ((packets - 1) / 2) : 0;
  std::vector<double> g(d);
  for (int j = 0; j < d; ++j) {
    double lane[4] = {0.0, 0.0, 0.0, 0.0};
    for (int i = 0; i < blocked; i += 4) {
      for (int a = 0; a < 4; ++a) {
        const bool fused = j % 8 > 0 || i < paired;
        lane[a] = fused ? Fma(p(i + a, j), c[i + a], lane[a])
                        : AddRounded(p(i + a, j), c[i + a], lane[a]);
      }
    }
    double s = (lane[0] + lane[1]) + (lane[2] + lane[3]);
    for (int i = blocked; i < n; ++i) s = Fma(p(i, j), c[i], s);
    g[j] = Fma(-q[j], sum_c, s);
  }
  return g;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, 8) == 0; }

TEST(RbfGradient, FollowsItsDocumentedOrderOfOperationsBitForBit) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal(0.0, 1.0);
  int compared = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int n = 1 + trial % 70, d = 1 + (trial / 7) % 19;
    Matrix p = Matrix::Zero(PaddedRows(n), d);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < d; ++j) p(i, j) = normal(rng) * std::exp(normal(rng));
    }
    std::vector<double> q(d), c(n);
    for (double& v : q) v = normal(rng);
    for (double& v : c) v = normal(rng) * std::exp(3.0 * normal(rng));
    for (bool mean_order : {false, true}) {
      const std::vector<double> want = Reference(q, p, n, c, mean_order);
      std::vector<double> got(d);
      RbfGradient(q.data(), p, n, c.data(), mean_order, got.data());
      for (int j = 0; j < d; ++j) {
        ASSERT_TRUE(SameBits(got[j], want[j]))
            << "n " << n << " d " << d << " j " << j << " mean order "
            << mean_order << ": " << got[j] << " against " << want[j];
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 4000);
}

TEST(SequentialSums, AddEachArrayInOrderWhateverTheCount) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal(0.0, 1.0);
  const int n = 53;
  std::vector<std::vector<double>> arrays(9, std::vector<double>(n));
  for (auto& a : arrays) {
    for (double& v : a) v = normal(rng) * std::exp(4.0 * normal(rng));
  }
  for (int count = 1; count <= 9; ++count) {
    std::vector<const double*> c;
    for (int a = 0; a < count; ++a) c.push_back(arrays[a].data());
    std::vector<double> sums(count);
    SequentialSums(c.data(), count, n, sums.data());
    for (int a = 0; a < count; ++a) {
      double want = 0.0;
      for (int i = 0; i < n; ++i) want += arrays[a][i];
      EXPECT_TRUE(SameBits(sums[a], want)) << count << " " << a;
    }
  }
}

}  // namespace
}  // namespace internal
}  // namespace riskmpc
