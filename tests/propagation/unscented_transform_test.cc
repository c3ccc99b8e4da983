#include "riskmpc/propagation/unscented_transform.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <string>

#include "test_models.h"

namespace riskmpc {
namespace {

using testing_models::PolarMoments;
using testing_models::PolarMonteCarlo;

using PointSet = UnscentedTransform::PointSet;

UnscentedTransform Make(int n, PointSet set, double alpha = 1.0,
                        double beta = 2.0, double kappa = 0.0,
                        double lambda = 1.0) {
  UnscentedTransform::Options o;
  o.point_set = set;
  o.alpha = alpha;
  o.beta = beta;
  o.kappa = kappa;
  o.lambda = lambda;
  UnscentedTransform ut;
  std::string error;
  EXPECT_TRUE(UnscentedTransform::Create(n, o, &ut, &error)) << error;
  return ut;
}

Eigen::MatrixXd RandomCovariance(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd a(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) a(i, j) = normal(rng);
  }
  return a * a.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
}

class UnscentedPointSets : public ::testing::TestWithParam<PointSet> {};

TEST_P(UnscentedPointSets, IsExactForLinearMaps) {
  const int n = 4;
  const UnscentedTransform ut = Make(n, GetParam());
  const Eigen::MatrixXd cov = RandomCovariance(n, 3);
  Eigen::VectorXd mean(n);
  mean << 1.0, -2.0, 0.5, 3.0;
  Eigen::MatrixXd a(3, n);
  a << 1, 2, 0, -1, 0.5, 0, 3, 1, -2, 1, 1, 0;
  Eigen::Vector3d b(0.1, -0.2, 0.3);
  Eigen::VectorXd m;
  Eigen::MatrixXd p;
  std::string error;
  ASSERT_TRUE(ut.Transform(
      mean, cov,
      [&](const Eigen::VectorXd& x, Eigen::VectorXd* y) {
        *y = a * x + b;
        return true;
      },
      &m, &p, &error))
      << error;
  EXPECT_LT((m - (a * mean + b)).norm(), 1e-12);
  const Eigen::MatrixXd expected = a * cov * a.transpose();
  EXPECT_LT((p - expected).norm(), 1e-10 * expected.norm());
}

TEST_P(UnscentedPointSets, MeanWeightsSumToOne) {
  for (int n : {1, 4, 8}) {
    const UnscentedTransform ut = Make(n, GetParam());
    EXPECT_NEAR(ut.mean_weights().sum(), 1.0, 1e-14) << "n = " << n;
    EXPECT_EQ(ut.num_points(), 2 * n + 1);
  }
}

INSTANTIATE_TEST_SUITE_P(AllSets, UnscentedPointSets,
                         ::testing::Values(PointSet::kScaled,
                                           PointSet::kSymmetric,
                                           PointSet::kCubature));

// Reference-code defect 4: the centre covariance weight must use the same
// denominator as the mean weights, W_c^(0) = W_m^(0) + 1 - alpha^2 + beta,
// and the other points share W = 1 / (2 (n + lambda)) in both vectors.
TEST(UnscentedTransform, CovarianceWeightsFollowTheMeanWeightsDenominator) {
  for (int n : {4, 8}) {
    const double alpha = 0.5, beta = 2.0, kappa = 1.0;
    const UnscentedTransform ut =
        Make(n, PointSet::kScaled, alpha, beta, kappa);
    const double lambda = alpha * alpha * (n + kappa) - n;
    EXPECT_NEAR(ut.mean_weights()[0], lambda / (n + lambda), 1e-12);
    EXPECT_NEAR(ut.cov_weights()[0],
                lambda / (n + lambda) + 1.0 - alpha * alpha + beta, 1e-12);
    for (int i = 1; i < ut.num_points(); ++i) {
      EXPECT_DOUBLE_EQ(ut.mean_weights()[i], 1.0 / (2.0 * (n + lambda)));
      EXPECT_DOUBLE_EQ(ut.cov_weights()[i], ut.mean_weights()[i]);
    }
    EXPECT_NEAR(ut.cov_weights().sum(), 2.0 - alpha * alpha + beta, 1e-12);
    EXPECT_NEAR(ut.spread(), std::sqrt(n + lambda), 1e-14);
  }
}

// The paper code's alpha = 1e-2, beta = 2, kappa = 0 for n = 4.
TEST(UnscentedTransform, SmallAlphaGivesThePaperWeights) {
  const UnscentedTransform ut = Make(4, PointSet::kScaled, 1e-2);
  EXPECT_NEAR(ut.mean_weights()[0], -9999.0, 1e-6);
  EXPECT_NEAR(ut.cov_weights()[0], -9999.0 + 3.0 - 1e-4, 1e-6);
  EXPECT_NEAR(ut.mean_weights()[1], 1250.0, 1e-8);
}

TEST(UnscentedTransform, SmallAlphaStaysExactOnLinearMaps) {
  const int n = 4;
  const UnscentedTransform ut = Make(n, PointSet::kScaled, 1e-2);
  const Eigen::MatrixXd cov = RandomCovariance(n, 5);
  Eigen::VectorXd mean = Eigen::VectorXd::LinSpaced(n, 10.0, 40.0);
  Eigen::MatrixXd a = RandomCovariance(n, 6);
  Eigen::VectorXd m;
  Eigen::MatrixXd p;
  std::string error;
  ASSERT_TRUE(ut.Transform(
      mean, cov,
      [&](const Eigen::VectorXd& x, Eigen::VectorXd* y) {
        *y = a * x;
        return true;
      },
      &m, &p, &error));
  // Cancellation against W0 = -9999 costs about four digits.
  EXPECT_LT((m - a * mean).norm(), 1e-9 * (a * mean).norm());
  const Eigen::MatrixXd expected = a * cov * a.transpose();
  EXPECT_LT((p - expected).norm(), 1e-8 * expected.norm());
}

// Reference-code defect 2: the factor must be lower triangular and
// reproduce Sigma (an upper factor R has R R^T != Sigma).
TEST(LowerSquareRoot, IsLowerTriangularAndReproducesTheCovariance) {
  const Eigen::MatrixXd cov = RandomCovariance(6, 11);
  Eigen::MatrixXd l;
  int repaired = -1;
  std::string error;
  ASSERT_TRUE(LowerSquareRoot(cov, &l, &repaired, &error)) << error;
  EXPECT_EQ(repaired, 0);
  for (int i = 0; i < 6; ++i) {
    for (int j = i + 1; j < 6; ++j) EXPECT_EQ(l(i, j), 0.0);
  }
  EXPECT_LT((l * l.transpose() - cov).norm(), 1e-12 * cov.norm());
  const Eigen::MatrixXd eigen_l = cov.llt().matrixL();
  EXPECT_LT((l - eigen_l).norm(), 1e-12 * cov.norm());
}

TEST(LowerSquareRoot, RepairsZeroAndRankDeficientCovariances) {
  Eigen::MatrixXd l;
  int repaired = 0;
  std::string error;
  ASSERT_TRUE(
      LowerSquareRoot(Eigen::MatrixXd::Zero(4, 4), &l, &repaired, &error));
  EXPECT_EQ(repaired, 4);
  EXPECT_TRUE(l.isZero(0.0));
  // Rank 2: v v^T + w w^T.
  Eigen::Vector4d v(1, 2, 0, -1), w(0, 1, 1, 1);
  const Eigen::MatrixXd cov = v * v.transpose() + w * w.transpose();
  ASSERT_TRUE(LowerSquareRoot(cov, &l, &repaired, &error));
  EXPECT_EQ(repaired, 2);
  EXPECT_TRUE(l.allFinite());
  EXPECT_LT((l * l.transpose() - cov).norm(), 1e-10 * cov.norm());
}

TEST(LowerSquareRoot, RejectsNonFiniteAndNonSquareInput) {
  Eigen::MatrixXd l;
  std::string error;
  Eigen::MatrixXd bad = Eigen::MatrixXd::Identity(3, 3);
  bad(1, 1) = std::nan("");
  EXPECT_FALSE(LowerSquareRoot(bad, &l, nullptr, &error));
  EXPECT_NE(error.find("not finite"), std::string::npos);
  EXPECT_FALSE(
      LowerSquareRoot(Eigen::MatrixXd::Zero(2, 3), &l, nullptr, &error));
  EXPECT_NE(error.find("2 x 3"), std::string::npos);
}

// Reference-code defect 1: sigma points are mean +- spread * columns of the
// square root; their weighted scatter reproduces Sigma (with Sigma itself
// in place of its root the scatter would be Sigma^2).
TEST(UnscentedTransform, SigmaPointsUseTheSquareRootOfTheCovariance) {
  const int n = 4;
  const UnscentedTransform ut = Make(n, PointSet::kScaled, 1.0, 0.0, 1.0);
  Eigen::MatrixXd cov = RandomCovariance(n, 2);
  cov *= 3.0;  // far from idempotent
  const Eigen::VectorXd mean = Eigen::VectorXd::Constant(n, 2.0);
  Eigen::MatrixXd pts;
  std::string error;
  ASSERT_TRUE(ut.SigmaPoints(mean, cov, &pts, &error)) << error;
  EXPECT_EQ(pts.col(0), mean);
  Eigen::MatrixXd scatter = Eigen::MatrixXd::Zero(n, n);
  for (int i = 1; i < pts.cols(); ++i) {
    const Eigen::VectorXd d = pts.col(i) - mean;
    scatter += ut.cov_weights()[i] * d * d.transpose();
  }
  EXPECT_LT((scatter - cov).norm(), 1e-12 * cov.norm());
  // Points come in symmetric pairs along the lower factor's columns.
  const Eigen::MatrixXd l = cov.llt().matrixL();
  for (int i = 0; i < n; ++i) {
    EXPECT_LT((pts.col(1 + i) - mean - ut.spread() * l.col(i)).norm(), 1e-12);
    EXPECT_LT((pts.col(1 + n + i) - mean + ut.spread() * l.col(i)).norm(),
              1e-12);
  }
}

TEST(UnscentedTransform, RejectsInvalidOptionsNamingTheField) {
  UnscentedTransform ut;
  std::string error;
  UnscentedTransform::Options o;
  o.alpha = -1.0;
  EXPECT_FALSE(UnscentedTransform::Create(4, o, &ut, &error));
  EXPECT_NE(error.find("alpha"), std::string::npos);
  EXPECT_NE(error.find("-1"), std::string::npos);
  o = UnscentedTransform::Options();
  o.point_set = PointSet::kSymmetric;
  o.lambda = -5.0;
  EXPECT_FALSE(UnscentedTransform::Create(4, o, &ut, &error));
  EXPECT_NE(error.find("lambda"), std::string::npos);
}

// Polar to Cartesian (Julier and Uhlmann): r ~ N(1, 0.02^2),
// theta ~ N(pi/2, (15 deg)^2). 10^6-sample Monte Carlo as the oracle.
class PolarToCartesian : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    mu_ = new Eigen::Vector2d(1.0, M_PI / 2);
    cov_ = new Eigen::Matrix2d(
        Eigen::Vector2d(0.02 * 0.02, std::pow(15.0 * M_PI / 180, 2))
            .asDiagonal());
    truth_ = new PolarMoments(PolarMonteCarlo(*mu_, *cov_, 1000000));
  }
  static void TearDownTestSuite() {
    delete mu_;
    delete cov_;
    delete truth_;
  }
  static bool Polar(const Eigen::VectorXd& x, Eigen::VectorXd* y) {
    *y = Eigen::Vector2d(x[0] * std::cos(x[1]), x[0] * std::sin(x[1]));
    return true;
  }
  static Eigen::Vector2d* mu_;
  static Eigen::Matrix2d* cov_;
  static PolarMoments* truth_;
};
Eigen::Vector2d* PolarToCartesian::mu_ = nullptr;
Eigen::Matrix2d* PolarToCartesian::cov_ = nullptr;
PolarMoments* PolarToCartesian::truth_ = nullptr;

TEST_F(PolarToCartesian, MonteCarloOracleMatchesTheClosedFormMean) {
  // E[r sin t] = mu_r sin(mu_t) exp(-s_t^2 / 2).
  const double expected = std::exp(-0.5 * (*cov_)(1, 1));
  EXPECT_NEAR(truth_->mean[1], expected, 2e-4);
  EXPECT_NEAR(truth_->mean[0], 0.0, 1e-3);
}

TEST_F(PolarToCartesian, UnscentedErrorsAreBelowLinearizationErrors) {
  // First-order linearization: h(mu), J Sigma J^T.
  const Eigen::Vector2d lin_mean(0.0, 1.0);
  Eigen::Matrix2d j;
  j << std::cos((*mu_)[1]), -(*mu_)[0] * std::sin((*mu_)[1]),
      std::sin((*mu_)[1]), (*mu_)[0] * std::cos((*mu_)[1]);
  const Eigen::Matrix2d lin_cov = j * (*cov_) * j.transpose();
  const double lin_mean_err = (lin_mean - truth_->mean).norm();
  const double lin_cov_err = (lin_cov - truth_->cov).norm();
  for (PointSet set :
       {PointSet::kScaled, PointSet::kSymmetric, PointSet::kCubature}) {
    const UnscentedTransform ut = Make(2, set);
    Eigen::VectorXd m;
    Eigen::MatrixXd p;
    std::string error;
    ASSERT_TRUE(ut.Transform(*mu_, *cov_, Polar, &m, &p, &error));
    EXPECT_LT((m - truth_->mean).norm(), 0.1 * lin_mean_err);
    EXPECT_LT((p - truth_->cov).norm(), lin_cov_err);
  }
}

// With alpha = 1e-2 the weights cancel heavily (the set tends to the
// second-order expansion), yet the result stays within 1e-3 (mean) and 10 %
// (covariance) of the truth, relative to their norms; first-order
// linearization is 3.5 % off in the mean here.
TEST_F(PolarToCartesian, SmallAlphaStaysAccurate) {
  const UnscentedTransform ut = Make(2, PointSet::kScaled, 1e-2);
  Eigen::VectorXd m;
  Eigen::MatrixXd p;
  std::string error;
  ASSERT_TRUE(ut.Transform(*mu_, *cov_, Polar, &m, &p, &error));
  EXPECT_LT((m - truth_->mean).norm(), 1e-3 * truth_->mean.norm());
  EXPECT_LT((p - truth_->cov).norm(), 0.1 * truth_->cov.norm());
}

}  // namespace
}  // namespace riskmpc
