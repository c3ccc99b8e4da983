// The GP kernel's exponential and kernel vector against std::exp.
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <limits>
#include <random>

#include "rbf_internal.h"

namespace riskmpc {
namespace internal {
namespace {

double RelativeError(double got, double want) {
  return std::abs(got - want) / want;
}

TEST(ExpKernelRange, IsWithinTwoUlpOfStdExpOverItsRange) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> x_of(-0.5 * kFarSquared, 0.0);
  double worst = 0.0;
  for (int i = 0; i < 50000; ++i) {
    const double x[4] = {x_of(rng), x_of(rng), 1e-3 * x_of(rng) / kFarSquared,
                         -0.5 * kFarSquared * i / 49999.0};
    Double4 e = {x[0], x[1], x[2], x[3]};
    ExpKernelRange(e);
    for (int a = 0; a < 4; ++a) {
      worst = std::max(worst, RelativeError(e[a], std::exp(x[a])));
    }
  }
  EXPECT_LE(worst, 2.0 * DBL_EPSILON);
  Double4 zero = {0.0, -0.0, 0.0, 0.0};
  ExpKernelRange(zero);
  EXPECT_EQ(zero[1], 1.0);
}

TEST(ExpKernelRange, IsZeroBeyondTheCutoffAndNormalUpToIt) {
  const double inf = std::numeric_limits<double>::infinity();
  const double edge = -0.5 * kFarSquared;
  const double beyond[4] = {std::nextafter(edge, -inf), -1e3, -1e300, -inf};
  Double4 e = {beyond[0], beyond[1], beyond[2], beyond[3]};
  ExpKernelRange(e);
  for (int a = 0; a < 4; ++a) EXPECT_EQ(e[a], 0.0) << beyond[a];
  Double4 edges = {edge, edge, edge, edge};
  ExpKernelRange(edges);
  const double at_edge = edges[0];
  EXPECT_GE(at_edge, DBL_MIN);  // normal, not subnormal
  EXPECT_LE(RelativeError(at_edge, std::exp(edge)), 2.0 * DBL_EPSILON);
}

// Every n % 4 takes the padded tail; the points matrix has spare rows.
TEST(RbfVector, MatchesTheDirectSumForEveryTailLength) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 2.0);
  for (int n = 1; n <= 13; ++n) {
    Matrix points(n + 3, 6);
    for (int i = 0; i < points.rows(); ++i) {
      for (int j = 0; j < 6; ++j) points(i, j) = normal(rng);
    }
    points(n - 1, 0) = 60.0;  // beyond the cutoff: exactly zero
    double q[6], k[16];
    for (double& v : q) v = normal(rng);
    const double sf2 = 1.7;
    RbfVector(q, points, n, sf2, k);
    for (int i = 0; i < n; ++i) {
      double r2 = 0.0;
      for (int j = 0; j < 6; ++j) r2 += std::pow(points(i, j) - q[j], 2);
      if (i == n - 1) {
        EXPECT_EQ(k[i], 0.0);
      } else {
        // The sums may round differently (fused multiply-adds): the
        // exponential turns an ulp of r2 into 0.5 r2 ulp relative.
        EXPECT_LE(RelativeError(k[i], sf2 * std::exp(-0.5 * r2)),
                  4.0 * DBL_EPSILON * (1.0 + r2))
            << "n = " << n << ", i = " << i;
      }
    }
  }
}

// The grouped and eight-lane paths do the same operations lane by lane, so
// the closed loop does not depend on the CPU's vector width.
TEST(RbfVector, EveryPathGivesTheSameBitsForEverySizeUpToSixtyFive) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal(0.0, 1.5);
  for (int n = 1; n <= 65; ++n) {
    for (int padded = 0; padded < 2; ++padded) {
      Matrix points(padded ? PaddedRows(n) : n, 6);
      for (int i = 0; i < points.rows(); ++i) {
        for (int j = 0; j < 6; ++j) points(i, j) = normal(rng);
      }
      double q[6], four[72], wide[72];
      for (double& v : q) v = normal(rng);
      RbfVector(q, points, n, 1.3, four);
      RbfVectorWide(q, points, n, 1.3, wide);
      for (int i = 0; i < n; ++i) {
        // Exact equality: both are the same sequence of IEEE operations.
        EXPECT_EQ(four[i], wide[i]) << "n = " << n << ", i = " << i;
      }
      // The reference: one packet of four at a time, no grouping.
      for (int i = 0; i + 4 <= n; i += 4) {
        Double4 r2 = {0.0, 0.0, 0.0, 0.0};
        for (int j = 0; j < 6; ++j) {
          const Double4 v = *FourAt(&points(i, j)) - q[j];
          AddSquare(v, &r2);
        }
        r2 *= -0.5;
        ExpKernelRange(r2);
        r2 *= 1.3;
        for (int a = 0; a < 4; ++a) {
          EXPECT_EQ(four[i + a], r2[a]) << "n = " << n << ", i = " << i + a;
        }
      }
    }
  }
}

}  // namespace
}  // namespace internal
}  // namespace riskmpc
