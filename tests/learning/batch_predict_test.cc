// The exact GP's batch chunk (kernel rows, mean sums, substitution) on four
// and, where the CPU has AVX-512, eight lanes, against a direct evaluation.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "batch_internal.h"
#include "triangular_internal.h"

namespace riskmpc {
namespace internal {
namespace {

std::vector<BatchIsa> AvailableIsas() {
  std::vector<BatchIsa> isas = {BatchIsa::kFourLanes};
  if (BatchIsaAvailable(BatchIsa::kEightLanes)) {
    isas.push_back(BatchIsa::kEightLanes);
  }
  return isas;
}

// The chunk's arguments over Eigen storage (alpha may be empty: no mean).
BatchChunkArgs ChunkArgs(int n, double sf2, const Eigen::MatrixXd& points,
                         const Eigen::MatrixXd& factor,
                         const Eigen::VectorXd& inv_diag,
                         const Eigen::MatrixXd& alpha) {
  BatchChunkArgs args;
  args.n = n;
  args.d = static_cast<int>(points.cols());
  args.sf2 = sf2;
  args.points = points.data();
  args.pld = points.rows();
  args.factor = factor.data();
  args.ld = factor.rows();
  args.inv_diag = inv_diag.data();
  args.alpha = alpha.data();
  args.ald = alpha.rows();
  args.num_alpha = static_cast<int>(alpha.cols());
  return args;
}

TEST(
    BatchPredict,
    EveryLaneWidthAndChunkFillMatchesDirectEvaluationForEverySizeUpToFortyThree) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  const int d = 3, outputs = 2;
  const double sf2 = 1.7, sn2 = 0.05;
  for (int n = 1; n <= 43; ++n) {
    const int pld = n + 5, ld = n + 2;
    Eigen::MatrixXd points = Eigen::MatrixXd::Zero(pld, d);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < d; ++j) points(i, j) = g(rng);
    }
    Eigen::MatrixXd k(n, n);
    for (int a = 0; a < n; ++a) {
      for (int b = 0; b < n; ++b) {
        k(a, b) = sf2 * std::exp(-0.5 *
                                 (points.row(a) - points.row(b)).squaredNorm());
      }
    }
    k.diagonal().array() += sn2;
    const Eigen::MatrixXd l = Eigen::LLT<Eigen::MatrixXd>(k).matrixL();
    Eigen::MatrixXd factor = Eigen::MatrixXd::Zero(ld, ld);
    factor.topLeftCorner(n, n) = l;
    Eigen::VectorXd inv_diag(ld);
    PrepareForSolves(&factor, n, &inv_diag);
    Eigen::MatrixXd alpha(n + 1, outputs);
    for (int i = 0; i <= n; ++i) {
      for (int o = 0; o < outputs; ++o) alpha(i, o) = g(rng);
    }
    const BatchChunkArgs args =
        ChunkArgs(n, sf2, points, factor, inv_diag, alpha);
    std::vector<double> qz(d * kBatchLanes);
    for (double& v : qz) v = 1.5 * g(rng);
    for (BatchIsa isa : AvailableIsas()) {
      // A chunk's used inputs select how many vectors it runs on: 4, 8, 16.
      for (int lanes : {3, 4, 5, 8, 9, 16}) {
        std::vector<double> kr(n * kBatchLanes), mean(outputs * kBatchLanes);
        double sum_sq[kBatchLanes];
        PredictChunk(args, qz.data(), kr.data(), mean.data(), sum_sq, isa,
                     lanes);
        for (int c = 0; c < lanes; ++c) {
          Eigen::VectorXd ks(n);
          for (int i = 0; i < n; ++i) {
            double r2 = 0.0;
            for (int j = 0; j < d; ++j) {
              const double diff = qz[j * kBatchLanes + c] - points(i, j);
              r2 += diff * diff;
            }
            ks(i) = sf2 * std::exp(-0.5 * r2);
          }
          const double expected_sq =
              l.triangularView<Eigen::Lower>().solve(ks).squaredNorm();
          EXPECT_NEAR(sum_sq[c], expected_sq, 1e-12 * (1.0 + expected_sq))
              << "n = " << n << ", lane " << c;
          for (int o = 0; o < outputs; ++o) {
            const double expected = ks.dot(alpha.col(o).head(n));
            EXPECT_NEAR(mean[o * kBatchLanes + c], expected,
                        1e-12 * (1.0 + std::abs(expected)))
                << "n = " << n << ", output " << o;
          }
        }
      }
    }
  }
}

// Without the variance the chunk leaves k* in its scratch: every kernel
// value within a few ulp of sf2 exp(-r^2 / 2) down to exp(-590), and exactly
// zero past the far cutoff (r^2 > 1200). For signal variances in and out of
// the range where the four-lane kernel folds sf2 into its table (2^-150 to
// 2^1000).
class BatchKernelValues : public ::testing::TestWithParam<double> {};

TEST_P(BatchKernelValues, FollowTheExponentialOverItsRangeAndVanishPastIt) {
  const int n = 37, d = 2;
  const double sf2 = GetParam();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd points(n, d);
  for (int i = 0; i < points.size(); ++i) points.data()[i] = u(rng);
  Eigen::MatrixXd factor = Eigen::MatrixXd::Identity(n, n);
  Eigen::VectorXd inv_diag = Eigen::VectorXd::Ones(n);
  BatchChunkArgs args = ChunkArgs(n, sf2, points, factor, inv_diag, {});
  args.variance = false;
  // Lane c sits at distance up to about 2.1 c from the data: r^2 from 0 to
  // about 1100 over lanes 0 .. 15, then lane 15 far past the cutoff.
  std::vector<double> qz(d * kBatchLanes);
  for (int c = 0; c < kBatchLanes; ++c) {
    const double t = c < 15 ? 1.6 * c : 40.0;
    qz[c] = t + 0.1 * u(rng);
    qz[kBatchLanes + c] = -t;
  }
  for (BatchIsa isa : AvailableIsas()) {
    std::vector<double> kr(n * kBatchLanes);
    PredictChunk(args, qz.data(), kr.data(), nullptr, nullptr, isa);
    for (int i = 0; i < n; ++i) {
      for (int c = 0; c < kBatchLanes; ++c) {
        double r2 = 0.0;
        for (int j = 0; j < d; ++j) {
          const double diff = qz[j * kBatchLanes + c] - points(i, j);
          r2 += diff * diff;
        }
        const double got = kr[i * kBatchLanes + c];
        if (r2 > 1200.0) {
          EXPECT_EQ(got, 0.0) << "lane " << c << ", r2 = " << r2;
          continue;
        }
        const double expected = sf2 * std::exp(-0.5 * r2);
        // A few ulp of the exponential, plus r2's own rounding (r2 / 2
        // times 2^-52, relative).
        EXPECT_NEAR(got, expected, (8e-16 + 2.3e-16 * r2) * expected)
            << "lane " << c << ", point " << i << ", r2 = " << r2;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(SignalVariances, BatchKernelValues,
                         ::testing::Values(1.3, 1e-60, 1e300, 1e305));

// Exact arguments (q = k / 64, so q^2 / 2 is a double and no distance is
// rounded): each kernel value within 2.5 ulp of exp(-q^2 / 2) in long
// double, over the whole range, and zero past it.
TEST(BatchPredict, KernelExponentialIsWithinTwoAndAHalfUlpOnExactArguments) {
  const Eigen::MatrixXd points = Eigen::MatrixXd::Zero(1, 1);
  const Eigen::MatrixXd factor = Eigen::MatrixXd::Identity(1, 1);
  const Eigen::VectorXd inv_diag = Eigen::VectorXd::Ones(1);
  BatchChunkArgs args = ChunkArgs(1, 1.0, points, factor, inv_diag, {});
  args.variance = false;
  for (BatchIsa isa : AvailableIsas()) {
    double worst = 0.0;
    for (int k0 = 0; k0 < 2300; k0 += kBatchLanes) {
      double qz[kBatchLanes], kr[kBatchLanes];
      for (int c = 0; c < kBatchLanes; ++c) qz[c] = (k0 + c) / 64.0;
      PredictChunk(args, qz, kr, nullptr, nullptr, isa);
      for (int c = 0; c < kBatchLanes; ++c) {
        const double x = -0.5 * qz[c] * qz[c];  // exact
        if (x < -600.0) {
          EXPECT_EQ(kr[c], 0.0) << "x = " << x;
          continue;
        }
        const long double e = std::exp(static_cast<long double>(x));
        const double rounded = static_cast<double>(e);
        const double ulp = rounded - std::nextafter(rounded, 0.0);
        const double err =
            static_cast<double>(std::fabs(kr[c] - e) / std::fabs(ulp));
        worst = std::max(worst, err);
        EXPECT_LE(err, 2.5) << "x = " << x;
      }
    }
    EXPECT_GT(worst, 0.0);  // the comparison saw rounding at all
  }
}

}  // namespace
}  // namespace internal
}  // namespace riskmpc
