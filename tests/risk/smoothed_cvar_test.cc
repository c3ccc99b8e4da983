#include "riskmpc/risk/smoothed_cvar.h"

#include <gtest/gtest.h>

#include <random>

#include "risk_test_util.h"

namespace riskmpc {
namespace {

using testing::EqualWeightSamples;
using testing::ExactCvar;
using testing::WeightedSamples;

// Random law with random positive weights, some atoms tied.
LossSamples RandomLaw(int n, std::mt19937* rng) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.1, 1.0);
  Eigen::VectorXd v(n), w(n);
  for (int i = 0; i < n; ++i) {
    v[i] = (i % 5 == 4) ? v[i - 1] : 2.0 * normal(*rng);
    w[i] = uniform(*rng);
  }
  return WeightedSamples(v, w / w.sum());
}

TEST(SmoothedEmpiricalCvar, LiesAboveTheExactCvarWithinItsBound) {
  std::mt19937 rng(17);
  for (double eps : {0.5, 0.9, 0.95, 0.99}) {
    for (double h : {1e-6, 1e-3, 0.1, 1.0}) {
      for (int trial = 0; trial < 30; ++trial) {
        const LossSamples s = RandomLaw(1 + trial * 7, &rng);
        const double exact = ExactCvar(s.values, s.mean_weights, eps);
        const double smooth = SmoothedEmpiricalCvar(s, eps, h, nullptr);
        EXPECT_GE(smooth, exact - 1e-12) << eps << " " << h;
        EXPECT_LE(smooth, exact + h / (8.0 * (1.0 - eps)) + 1e-12)
            << eps << " " << h;
      }
    }
  }
}

TEST(SmoothedEmpiricalCvar, MatchesTheClosedFormOfASingleAtom) {
  // One atom at L: z* = L - h (tau - 1/2), value L + h (1 - tau) / 2.
  for (double eps : {0.3, 0.95}) {
    const double h = 0.01, tau = 1.0 - eps;
    Eigen::VectorXd g;
    const LossSamples s = EqualWeightSamples(Eigen::VectorXd::Constant(6, 2.0));
    EXPECT_NEAR(SmoothedEmpiricalCvar(s, eps, h, &g), 2.0 + h * (1 - tau) / 2,
                1e-14);
    EXPECT_NEAR((g.array() - 1.0 / 6).abs().maxCoeff(), 0.0, 1e-12);
  }
}

TEST(SmoothedEmpiricalCvar, GradientIsTheTailWeightAwayFromTies) {
  // Atoms 1..20 with weight 1/20 and eps = 0.9: the tail is atoms 19, 20.
  Eigen::VectorXd v = Eigen::VectorXd::LinSpaced(20, 1.0, 20.0);
  Eigen::VectorXd g;
  const double value =
      SmoothedEmpiricalCvar(EqualWeightSamples(v), 0.9, 1e-3, &g);
  EXPECT_NEAR(value, 19.5, 1e-3 / 0.8);
  for (int i = 0; i < 20; ++i) {
    EXPECT_NEAR(g[i], i >= 18 ? 0.5 : 0.0, 1e-12) << i;
  }
}

TEST(SmoothedEmpiricalCvar, UsesThePositiveMassOfUnscentedWeights) {
  std::mt19937 rng(19);
  const LossSamples ut = testing::RandomUnscentedSamples(4, 1e-2, &rng);
  ASSERT_LT(ut.mean_weights[0], 0.0);
  const LossSamples outer =
      EqualWeightSamples(ut.values.tail(ut.size() - 1).eval());
  Eigen::VectorXd g;
  EXPECT_NEAR(SmoothedEmpiricalCvar(ut, 0.9, 1e-3, &g),
              SmoothedEmpiricalCvar(outer, 0.9, 1e-3, nullptr), 1e-12);
  EXPECT_EQ(g[0], 0.0);
  EXPECT_NEAR(g.sum(), 1.0, 1e-12);
}

TEST(SmoothedEmpiricalCvar, GradientSumsToOneAndIsNonNegative) {
  std::mt19937 rng(23);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::VectorXd g;
    SmoothedEmpiricalCvar(RandomLaw(3 + trial, &rng), 0.95, 0.05, &g);
    EXPECT_NEAR(g.sum(), 1.0, 1e-9);
    EXPECT_GE(g.minCoeff(), 0.0);
  }
}

}  // namespace
}  // namespace riskmpc
