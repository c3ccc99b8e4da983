#include "riskmpc/learning/sparse_gp.h"

#include <gtest/gtest.h>

#include <cmath>

#include "test_util.h"

namespace riskmpc {
namespace {

using testing::CentralDifference;
using testing::SmoothData;

GpHyperparameters Hyper(int d) {
  GpHyperparameters h = GpHyperparameters::Default(d);
  h.lengthscales *= 0.6;
  h.noise_variance = 0.05;
  return h;
}

TEST(SparseGp, WithInducingInputsAtTheDataEqualsTheExactGp) {
  Matrix x, y;
  SmoothData(20, 2, 2, 41, &x, &y);
  SparseGp::Options options;
  options.jitter = 1e-12;
  SparseGp sparse(options);
  GpFitReport sparse_report;
  ASSERT_TRUE(sparse.Fit(x, y, Hyper(2), x, &sparse_report))
      << sparse_report.message;
  GaussianProcess exact;
  GpFitReport exact_report;
  ASSERT_TRUE(exact.Fit(x, y, {Hyper(2)}, &exact_report));
  EXPECT_NEAR(sparse.Elbo(), exact_report.total_log_marginal_likelihood, 1e-6);
  for (int q = 0; q < 6; ++q) {
    const double xq[2] = {-1.5 + 0.6 * q, 0.8 - 0.3 * q};
    double m1[2], v1[2], dm1[4], dv1[4], m2[2], v2[2], dm2[4], dv2[4];
    ASSERT_TRUE(sparse.Predict(xq, m1, v1, dm1, dv1));
    ASSERT_TRUE(exact.Predict(xq, m2, v2, dm2, dv2));
    for (int o = 0; o < 2; ++o) {
      EXPECT_NEAR(m1[o], m2[o], 1e-6);
      EXPECT_NEAR(v1[o], v2[o], 1e-6);
    }
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(dm1[i], dm2[i], 1e-6);
      EXPECT_NEAR(dv1[i], dv2[i], 1e-6);
    }
  }
}

TEST(SparseGp, BoundIsBelowTheExactLikelihoodAndGrowsWithInducingInputs) {
  Matrix x, y;
  SmoothData(200, 3, 1, 42, &x, &y);
  GaussianProcess exact;
  GpFitReport exact_report;
  ASSERT_TRUE(exact.Fit(x, y, {Hyper(3)}, &exact_report));
  double previous = -1e300;
  for (int m : {5, 20, 60}) {
    SparseGp sparse;
    ASSERT_TRUE(sparse.Fit(x, y, Hyper(3), x.topRows(m), nullptr));
    EXPECT_LE(sparse.Elbo(), exact_report.total_log_marginal_likelihood + 1e-8);
    EXPECT_GE(sparse.Elbo(), previous);  // nested inducing sets
    previous = sparse.Elbo();
  }
}

TEST(SparseGp, JacobiansMatchCentralDifferences) {
  Matrix x, y;
  SmoothData(300, 6, 1, 43, &x, &y);
  SparseGp::Options options;
  options.num_inducing = 30;
  SparseGp sparse(options);
  ASSERT_TRUE(sparse.Fit(x, y, GpHyperparameters::Default(6), nullptr));
  EXPECT_EQ(sparse.NumInducing(), 30);
  const double xq[6] = {0.2, -0.4, 1.1, 0.0, -1.3, 0.7};
  double m, v, dm[6], dv[6];
  ASSERT_TRUE(sparse.Predict(xq, &m, &v, dm, dv));
  const auto fd_m = CentralDifference(
      [&](const double* in, double* out) {
        sparse.Predict(in, out, nullptr, nullptr, nullptr);
      },
      xq, 1, 6);
  const auto fd_v = CentralDifference(
      [&](const double* in, double* out) {
        sparse.Predict(in, nullptr, out, nullptr, nullptr);
      },
      xq, 1, 6);
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(dm[i], fd_m[i], 1e-6 * std::max(1.0, std::abs(fd_m[i])));
    EXPECT_NEAR(dv[i], fd_v[i], 1e-6 * std::max(1.0, std::abs(fd_v[i])));
  }
}

TEST(SparseGp, RejectsBadInputWithAMessage) {
  Matrix x, y;
  SmoothData(20, 2, 1, 44, &x, &y);
  SparseGp sparse;
  GpFitReport report;
  EXPECT_FALSE(sparse.Fit(x, y.topRows(3), Hyper(2), &report));
  EXPECT_NE(report.message.find("mismatched"), std::string::npos);
  EXPECT_FALSE(sparse.Fit(x, y, Hyper(2), Matrix::Zero(3, 5), &report));
  EXPECT_NE(report.message.find("inducing"), std::string::npos);
  Matrix bad = x;
  bad(3, 1) = std::nan("");
  EXPECT_FALSE(sparse.Fit(bad, y, Hyper(2), &report));
  EXPECT_NE(report.message.find("X(3, 1)"), std::string::npos);
  EXPECT_FALSE(sparse.Fit(x.topRows(1), y.topRows(1), Hyper(2), &report));
  EXPECT_NE(report.message.find("M = 1"), std::string::npos);
  EXPECT_FALSE(sparse.fitted());
}

}  // namespace
}  // namespace riskmpc
