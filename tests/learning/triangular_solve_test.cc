// The GPs' blocked triangular solves against Eigen's.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <random>

#include "triangular_internal.h"

namespace riskmpc {
namespace internal {
namespace {

// A lower factor with a leading dimension larger than n (as the GP's
// capacity-sized storage) and garbage above the diagonal. A diagonal near
// one keeps the condition number moderate, so that the solves agree with
// Eigen's to round-off.
Eigen::MatrixXd RandomFactor(int n, int ld, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd l(ld, n);
  for (int c = 0; c < n; ++c) {
    for (int r = 0; r < ld; ++r) l(r, c) = r < c ? 1e300 : 0.3 * u(*rng);
    l(c, c) = 1.0 + 0.5 * std::abs(u(*rng));
  }
  return l;
}

TEST(TriangularSolve,
     TheSolvesWithLAndItsMirroredTransposeMatchEigenUpToSizeFortyOne) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int n = 1; n <= 41; ++n) {
    const int ld = n + 3;
    const Eigen::MatrixXd l = RandomFactor(n, ld, &rng);
    const Eigen::MatrixXd lower = l.topRows(n).triangularView<Eigen::Lower>();
    const Eigen::VectorXd inv_diag = lower.diagonal().cwiseInverse();
    Eigen::VectorXd b(n);
    for (int i = 0; i < n; ++i) b(i) = u(rng);

    const Eigen::VectorXd want = lower.triangularView<Eigen::Lower>().solve(b);
    Eigen::VectorXd got = b;
    SolveLower(l.data(), ld, n, inv_diag.data(), got.data());
    EXPECT_LE((got - want).norm(), 1e-13 * want.norm()) << "n = " << n;

    const Eigen::VectorXd want_t =
        lower.transpose().triangularView<Eigen::Upper>().solve(b);
    Eigen::MatrixXd mirrored = l;
    MirrorLower(mirrored.data(), ld, n);
    EXPECT_EQ(
        mirrored.topRows(n).triangularView<Eigen::Lower>().toDenseMatrix(),
        lower);
    EXPECT_EQ(
        mirrored.topRows(n).triangularView<Eigen::Upper>().toDenseMatrix(),
        lower.transpose());
    Eigen::VectorXd got_t = b;
    SolveUpper(mirrored.data(), ld, n, inv_diag.data(), got_t.data());
    EXPECT_LE((got_t - want_t).norm(), 1e-13 * want_t.norm()) << "n = " << n;
  }
}

TEST(TriangularSolve, SolvesTheFactorOfAKernelMatrixToItsConditionNumber) {
  // K = L L^T from 60 close points: (L L^T) x = b to the accuracy K's
  // condition number allows, the property the GP needs.
  const int n = 60;
  Eigen::MatrixXd k(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const double d = 0.05 * (i - j);
      k(i, j) = std::exp(-0.5 * d * d) + (i == j ? 1e-4 : 0.0);
    }
  }
  Eigen::MatrixXd l = k.llt().matrixL();
  MirrorLower(l.data(), n, n);
  const Eigen::VectorXd inv_diag = l.diagonal().cwiseInverse();
  Eigen::VectorXd x_true(n);
  for (int i = 0; i < n; ++i) x_true(i) = std::sin(0.3 * i);
  const Eigen::VectorXd b = k * x_true;
  Eigen::VectorXd x = b;
  SolveLower(l.data(), n, n, inv_diag.data(), x.data());
  SolveUpper(l.data(), n, n, inv_diag.data(), x.data());
  const Eigen::VectorXd eigen = k.llt().solve(b);
  // Same accuracy as Eigen's solve, relative to the solution.
  EXPECT_LE((x - eigen).norm(), 1e-6 * x_true.norm());
  EXPECT_LE((k * x - b).norm(), 1e-12 * b.norm());
}

}  // namespace
}  // namespace internal
}  // namespace riskmpc
