#include "riskmpc/risk/loss_moments.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>

#include "risk_test_util.h"

namespace riskmpc {
namespace {

TEST(SmoothSigma, StaysWithinItsBoundOfTheClippedSquareRoot) {
  for (double s : {1e-4, 1e-3, 0.1}) {
    for (double v = -100.0; v <= 100.0; v += 0.01) {
      const double exact = std::sqrt(std::max(v, 0.0));
      const double smooth = SmoothSigma(v, s, nullptr);
      EXPECT_GE(smooth, exact) << v;
      EXPECT_LE(smooth - exact, s / std::sqrt(2.0) * (1.0 + 1e-12)) << v;
    }
    // The bound is reached at v = 0.
    EXPECT_NEAR(SmoothSigma(0.0, s, nullptr), s / std::sqrt(2.0), 1e-15);
  }
}

TEST(SmoothSigma, IsDifferentiableAtAndBelowZeroVariance) {
  const double s = 1e-3;
  for (double v : {-1e-3, -1e-6, 0.0, 1e-7, 2.0}) {
    double d = 0.0;
    SmoothSigma(v, s, &d);
    const double h = 1e-9 * std::max(1.0, std::abs(v));
    const double fd =
        (SmoothSigma(v + h, s, nullptr) - SmoothSigma(v - h, s, nullptr)) /
        (2 * h);
    EXPECT_NEAR(d, fd, 1e-6 * std::abs(d) + 1e-9) << v;
    EXPECT_GT(d, 0.0) << v;
  }
}

TEST(SmoothSigma, KeepsPrecisionForLargeNegativeVariances) {
  // sigma^2 = s^4 / (2 (sqrt(v^2 + s^4) - v)) -> s^4 / (4 |v|): positive,
  // not the 0 or NaN a naive (v + sqrt(v^2 + s^4)) / 2 gives.
  const double s = 1e-3, v = -1e3;
  const double sigma = SmoothSigma(v, s, nullptr);
  EXPECT_NEAR(sigma * sigma / (s * s * s * s / (4.0 * -v)), 1.0, 1e-9);
}

TEST(LossMoments, MatchesTheSampleSetsMeanAndVariance) {
  std::mt19937 rng(3);
  const LossSamples s = testing::RandomUnscentedSamples(4, 0.5, &rng);
  const LossMoments m = ComputeLossMoments(s, 1e-3);
  EXPECT_NEAR(m.mean, s.Mean(), 1e-12);
  EXPECT_NEAR(m.variance, s.Variance(), 1e-10);
  EXPECT_NEAR(m.sigma, SmoothSigma(s.Variance(), 1e-3, nullptr), 1e-12);
}

// For a linear loss the unscented mean and variance are exact for any
// alpha, so the alpha = 1e-2 weights (W_0 about -9999) show how much the
// cancellation costs.
TEST(LossMoments, UnscentedVarianceOfALinearLossSurvivesTinyAlpha) {
  const int n = 4;
  Eigen::Matrix4d a;
  a << 1.0, 0.2, 0.0, 0.1, 0.2, 2.0, 0.3, 0.0, 0.0, 0.3, 0.5, 0.0, 0.1, 0.0,
      0.0, 0.8;
  const Eigen::Matrix4d cov = a * a.transpose();
  const Eigen::Matrix4d root = cov.llt().matrixL();
  const Eigen::Vector4d c(1.0, -2.0, 0.5, 3.0), mean(10.0, -3.0, 2.0, 5.0);
  for (double alpha : {1.0, 1e-1, 1e-2}) {
    const double lambda = alpha * alpha * n - n;
    LossSamples s;
    s.values.resize(2 * n + 1);
    s.mean_weights.setConstant(2 * n + 1, 0.5 / (n + lambda));
    s.cov_weights = s.mean_weights;
    s.mean_weights[0] = lambda / (n + lambda);
    s.cov_weights[0] = s.mean_weights[0] + 3.0 - alpha * alpha;
    s.values[0] = c.dot(mean);
    for (int i = 0; i < n; ++i) {
      s.values[1 + i] = c.dot(mean + std::sqrt(n + lambda) * root.col(i));
      s.values[1 + n + i] = c.dot(mean - std::sqrt(n + lambda) * root.col(i));
    }
    const LossMoments m = ComputeLossMoments(s, 1e-3);
    EXPECT_NEAR(m.mean, c.dot(mean), 1e-9) << alpha;
    EXPECT_NEAR(m.variance / c.dot(cov * c), 1.0, 1e-8) << alpha;
  }
}

TEST(LossMoments, GradientMatchesCentralDifferences) {
  std::mt19937 rng(4);
  for (double alpha : {1.0, 1e-2}) {
    const LossSamples s = testing::RandomUnscentedSamples(4, alpha, &rng);
    const LossMoments m = ComputeLossMoments(s, 1e-3);
    Eigen::VectorXd g;
    m.Gradient(s, 0.7, 2.5, &g);
    LossSamples t = s;
    for (int i = 0; i < s.size(); ++i) {
      const double fd = testing::RichardsonDerivative(
          [&](double x) {
            t.values[i] = x;
            const LossMoments mt = ComputeLossMoments(t, 1e-3);
            return 0.7 * mt.mean + 2.5 * mt.sigma;
          },
          s.values[i], 1e-6);
      t.values[i] = s.values[i];
      EXPECT_NEAR(g[i], fd, 1e-5 * (1.0 + g.cwiseAbs().maxCoeff()))
          << "alpha " << alpha << " sample " << i;
    }
  }
}

}  // namespace
}  // namespace riskmpc
