// Measures defined here, through the autodiff adapter and one registration
// line each, join the conformance suite (risk_measure_conformance_test.cc)
// with no other file touched.
#include "riskmpc/risk/autodiff_risk_measure.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "risk_test_util.h"

namespace riskmpc {
namespace {

// cvar_moment written as a functor: mu + gamma * smooth sigma.
struct MomentBoundFunctor {
  explicit MomentBoundFunctor(const RiskOptions& o)
      : gamma(std::sqrt(o.epsilon / (1 - o.epsilon))), s(o.sigma_smoothing) {}
  template <typename T>
  T operator()(const LossSamples& samples, const T* values) const {
    using std::sqrt;
    T mean(0.0), var(0.0);
    for (int i = 0; i < samples.size(); ++i) {
      mean += samples.mean_weights[i] * values[i];
    }
    for (int i = 0; i < samples.size(); ++i) {
      var += samples.cov_weights[i] * (values[i] - mean) * (values[i] - mean);
    }
    const double s4 = s * s * s * s;
    return mean + gamma * sqrt(0.5 * (var + sqrt(var * var + s4)));
  }
  double gamma, s;
};

// Entropic risk t log E exp(L / t) under the non-negative part of the mean
// weights: monotone and translation equivariant, not homogeneous.
struct EntropicFunctor {
  explicit EntropicFunctor(const RiskOptions&) {}
  template <typename T>
  T operator()(const LossSamples& samples, const T* values) const {
    using std::exp;
    using std::log;
    const double t = 0.5;
    T top = values[0];
    for (int i = 1; i < samples.size(); ++i) {
      if (values[i] > top) top = values[i];
    }
    T sum(0.0);
    double mass = 0.0;
    for (int i = 0; i < samples.size(); ++i) {
      const double w = std::max(samples.mean_weights[i], 0.0);
      mass += w;
      sum += w * exp((values[i] - top) / t);
    }
    return top + t * log(sum / mass);
  }
};

RISKMPC_REGISTER_AUTODIFF_RISK_MEASURE("test_autodiff_moment_bound",
                                       MomentBoundFunctor, false, true);
RISKMPC_REGISTER_AUTODIFF_RISK_MEASURE("test_autodiff_entropic",
                                       EntropicFunctor, true, false);

TEST(AutoDiffRiskMeasure, MatchesTheHandWrittenMomentBoundAcrossChunkSizes) {
  std::mt19937 rng(41);
  auto by_hand = testing::CreateOrDie("cvar_moment");
  auto by_jets = testing::CreateOrDie("test_autodiff_moment_bound");
  for (int n : {1, 7, 8, 9, 16, 17, 200}) {
    const LossSamples s = testing::RandomEqualWeightSamples(n, 1.0, 2.0, &rng);
    Eigen::VectorXd g_hand, g_jets;
    EXPECT_NEAR(by_jets->Evaluate(s, &g_jets), by_hand->Evaluate(s, &g_hand),
                1e-12);
    ASSERT_EQ(g_jets.size(), n);
    EXPECT_LT((g_jets - g_hand).cwiseAbs().maxCoeff(), 1e-12) << n;
  }
}

TEST(AutoDiffRiskMeasure, WiderStridesGiveTheSameGradient) {
  std::mt19937 rng(43);
  const RiskOptions o;
  AutoDiffRiskMeasure<EntropicFunctor, 1> narrow("narrow", EntropicFunctor(o));
  AutoDiffRiskMeasure<EntropicFunctor, 32> wide("wide", EntropicFunctor(o));
  const LossSamples s = testing::RandomUnscentedSamples(8, 0.5, &rng);
  Eigen::VectorXd g1, g32;
  EXPECT_DOUBLE_EQ(narrow.Evaluate(s, &g1), wide.Evaluate(s, &g32));
  EXPECT_LT((g1 - g32).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_EQ(wide.name(), "wide");
}

TEST(AutoDiffRiskMeasure, RefusesATakenName) {
  EXPECT_FALSE(RegisterAutoDiffRiskMeasure<EntropicFunctor>("cvar_moment"));
}

}  // namespace
}  // namespace riskmpc
