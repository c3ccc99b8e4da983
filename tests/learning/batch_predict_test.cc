// The exact GP's batch chunk (kernel rows, mean sums, substitution) on four
// and, where the CPU has AVX-512, eight lanes, against a direct evaluation.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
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

TEST(BatchPredict,
     EveryLaneWidthMatchesDirectEvaluationForEverySizeUpToFortyThree) {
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
    BatchChunkArgs args;
    args.n = n;
    args.d = d;
    args.sf2 = sf2;
    args.points = points.data();
    args.pld = pld;
    args.factor = factor.data();
    args.ld = ld;
    args.inv_diag = inv_diag.data();
    args.alpha = alpha.data();
    args.ald = alpha.rows();
    args.num_alpha = outputs;
    std::vector<double> qz(d * kBatchLanes);
    for (double& v : qz) v = 1.5 * g(rng);
    for (BatchIsa isa : AvailableIsas()) {
      std::vector<double> kr(n * kBatchLanes), mean(outputs * kBatchLanes);
      double sum_sq[kBatchLanes];
      PredictChunk(args, qz.data(), kr.data(), mean.data(), sum_sq, isa);
      for (int c = 0; c < kBatchLanes; ++c) {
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

}  // namespace
}  // namespace internal
}  // namespace riskmpc
