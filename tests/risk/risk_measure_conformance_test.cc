// The conformance suite: every registered risk measure, built-in or added
// later (see autodiff_risk_measure_test.cc), must pass these tests.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "risk_test_util.h"
#include "riskmpc/risk/risk_measure.h"

namespace riskmpc {
namespace {

using testing::CentralDifferences;
using testing::CreateOrDie;
using testing::EqualWeightSamples;
using testing::RandomEqualWeightSamples;
using testing::RandomUnscentedSamples;

struct NamedSamples {
  std::string label;
  LossSamples samples;
};

// UT sets of n = 4 and n = 8 (9 and 17 points, including the heavy
// cancellation of alpha = 1e-2), Monte Carlo sets, and a zero-variance set
// as at stage 0.
std::vector<NamedSamples> SampleSets() {
  std::mt19937 rng(7);
  std::vector<NamedSamples> sets;
  for (int k = 0; k < 3; ++k) {
    sets.push_back({"ut n=4 alpha=1", RandomUnscentedSamples(4, 1.0, &rng)});
    sets.push_back({"ut n=8 alpha=0.5", RandomUnscentedSamples(8, 0.5, &rng)});
    sets.push_back(
        {"ut n=4 alpha=1e-2", RandomUnscentedSamples(4, 1e-2, &rng)});
    sets.push_back({"mc 15", RandomEqualWeightSamples(15, 2.0, -1.0, &rng)});
    sets.push_back({"mc 200", RandomEqualWeightSamples(200, 1.0, 3.0, &rng)});
  }
  sets.push_back({"zero variance",
                  EqualWeightSamples(Eigen::VectorXd::Constant(9, -2.5))});
  LossSamples ut_zero = RandomUnscentedSamples(4, 1e-2, &rng);
  ut_zero.values.setConstant(1.25);
  sets.push_back({"ut zero variance", ut_zero});
  return sets;
}

// Rounding in the weighted sums grows with the size of the weights.
double WeightScale(const LossSamples& s) {
  return s.mean_weights.cwiseAbs().sum() + s.cov_weights.cwiseAbs().sum();
}

class RiskMeasureConformance : public ::testing::TestWithParam<std::string> {
 protected:
  std::unique_ptr<RiskMeasure> Create(const RiskOptions& options = {}) {
    return CreateOrDie(GetParam(), options);
  }
};

TEST_P(RiskMeasureConformance, ReportsItsRegistryName) {
  EXPECT_EQ(Create()->name(), GetParam());
}

TEST_P(RiskMeasureConformance, GradientMatchesCentralDifferences) {
  auto rho = Create();
  for (const auto& set : SampleSets()) {
    Eigen::VectorXd grad;
    const double value = rho->Evaluate(set.samples, &grad);
    ASSERT_TRUE(std::isfinite(value)) << set.label;
    ASSERT_EQ(grad.size(), set.samples.size()) << set.label;
    ASSERT_TRUE(grad.allFinite()) << set.label;
    const Eigen::VectorXd fd = CentralDifferences(*rho, set.samples, 1e-6);
    const double tol = 1e-6 * (1.0 + grad.cwiseAbs().maxCoeff()) +
                       1e-9 * WeightScale(set.samples);
    for (int i = 0; i < grad.size(); ++i) {
      EXPECT_NEAR(grad[i], fd[i], tol) << set.label << " sample " << i;
    }
  }
}

TEST_P(RiskMeasureConformance, GivesTheSameValueWithOrWithoutGradient) {
  auto rho = Create();
  Eigen::VectorXd grad(3);  // wrong size on purpose: must be resized
  for (const auto& set : SampleSets()) {
    const double with = rho->Evaluate(set.samples, &grad);
    EXPECT_EQ(grad.size(), set.samples.size());
    // Equal up to rounding: the gradient path may evaluate the same formula
    // in another order (Jets, fused multiply-adds), and the UT's large
    // weights amplify the last bits.
    const double without = rho->Evaluate(set.samples, nullptr);
    EXPECT_NEAR(
        with, without,
        1e-13 * (std::abs(with) + 1.0) * (1.0 + WeightScale(set.samples)))
        << set.label;
  }
}

TEST_P(RiskMeasureConformance, IsTranslationEquivariant) {
  auto rho = Create();
  for (const auto& set : SampleSets()) {
    const double base = rho->Evaluate(set.samples, nullptr);
    for (double c : {-12.0, 0.37, 5.0}) {
      LossSamples shifted = set.samples;
      shifted.values.array() += c;
      const double tol =
          1e-12 * WeightScale(set.samples) *
          (1.0 + std::abs(c) + set.samples.values.cwiseAbs().maxCoeff());
      EXPECT_NEAR(rho->Evaluate(shifted, nullptr), base + c, tol)
          << set.label << " c = " << c;
    }
  }
}

TEST_P(RiskMeasureConformance, StaysFiniteAndSmoothAtZeroVariance) {
  auto rho = Create();
  LossSamples s = EqualWeightSamples(Eigen::VectorXd::Constant(5, 0.0));
  Eigen::VectorXd grad;
  const double at_zero = rho->Evaluate(s, &grad);
  ASSERT_TRUE(std::isfinite(at_zero));
  ASSERT_TRUE(grad.allFinite());
  // Moving one sample by +-t changes rho by grad * t to first order on both
  // sides: no kink where the variance vanishes.
  for (int i = 0; i < 5; ++i) {
    for (double t : {1e-7, -1e-7}) {
      s.values[i] = t;
      EXPECT_NEAR(rho->Evaluate(s, nullptr) - at_zero, grad[i] * t, 1e-10)
          << "sample " << i << " moved by " << t;
      s.values[i] = 0.0;
    }
  }
}

TEST_P(RiskMeasureConformance, IsMonotoneWhenItSaysSo) {
  auto rho = Create();
  if (!rho->properties().monotone) GTEST_SKIP() << "not claimed";
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> up(0.0, 0.5);
  for (int trial = 0; trial < 20; ++trial) {
    LossSamples s = RandomEqualWeightSamples(25, 1.0, 0.0, &rng);
    LossSamples t = s;
    for (int i = 0; i < t.size(); ++i) t.values[i] += up(rng);
    EXPECT_LE(rho->Evaluate(s, nullptr), rho->Evaluate(t, nullptr) + 1e-12);
    Eigen::VectorXd grad;
    rho->Evaluate(s, &grad);
    EXPECT_GE(grad.minCoeff(), -1e-12);
  }
}

TEST_P(RiskMeasureConformance, IsPositivelyHomogeneousWhenItSaysSo) {
  // The claim is per set of options: check it at theta = 0 and at the default
  // radius, where a theta term would break it.
  bool claimed = false;
  for (double theta : {0.0, RiskOptions().theta}) {
    SCOPED_TRACE("theta = " + std::to_string(theta));
    RiskOptions options;
    options.theta = theta;
    // Tiny smoothing: homogeneity holds up to the smoothing errors.
    options.sigma_smoothing = 1e-9;
    options.cvar_smoothing = 1e-9;
    auto rho = Create(options);
    if (!rho->properties().positively_homogeneous) continue;
    claimed = true;
    std::mt19937 rng(13);
    for (int trial = 0; trial < 5; ++trial) {
      for (const LossSamples& s : {RandomEqualWeightSamples(30, 1.5, 0.5, &rng),
                                   RandomUnscentedSamples(4, 1.0, &rng)}) {
        const double base = rho->Evaluate(s, nullptr);
        for (double a : {0.25, 3.0}) {
          LossSamples scaled = s;
          scaled.values *= a;
          EXPECT_NEAR(rho->Evaluate(scaled, nullptr), a * base,
                      1e-7 * (1.0 + std::abs(a * base)))
              << "a = " << a;
        }
      }
    }
  }
  if (!claimed) GTEST_SKIP() << "not claimed";
}

std::vector<std::string> AllNames() { return RiskMeasureNames(); }

INSTANTIATE_TEST_SUITE_P(AllRegistered, RiskMeasureConformance,
                         ::testing::ValuesIn(AllNames()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return info.param;
                         });

}  // namespace
}  // namespace riskmpc
