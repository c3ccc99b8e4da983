// Closed-form measures at the paper's numbers, their ordering, the normal
// quantile, the options and the registry.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "risk_test_util.h"
#include "riskmpc/risk/normal_distribution.h"
#include "riskmpc/risk/risk_measure.h"

namespace riskmpc {
namespace {

using testing::CreateOrDie;
using testing::EqualWeightSamples;
using testing::ExactCvar;
using testing::RandomEqualWeightSamples;
using testing::RandomUnscentedSamples;
using testing::WeightedSamples;

// Mean mu and variance sigma^2 exactly: two atoms mu -+ sigma of weight 1/2.
LossSamples TwoPoint(double mu, double sigma) {
  return EqualWeightSamples(Eigen::Vector2d(mu - sigma, mu + sigma));
}

double Eval(const std::string& name, const LossSamples& s,
            const RiskOptions& options = {}) {
  return CreateOrDie(name, options)->Evaluate(s, nullptr);
}

TEST(NormalQuantile, MatchesTabulatedValuesAndInvertsTheCdf) {
  EXPECT_NEAR(NormalQuantile(0.95), 1.6448536269514722, 1e-14);
  EXPECT_NEAR(NormalQuantile(0.975), 1.9599639845400538, 1e-14);
  EXPECT_NEAR(NormalQuantile(0.5), 0.0, 1e-15);
  EXPECT_NEAR(NormalQuantile(1e-10), -6.361340902404056, 1e-11);
  for (double p : {1e-12, 1e-4, 0.1, 0.3, 0.7, 0.99, 1.0 - 1e-9}) {
    const double x = NormalQuantile(p);
    const double back = p < 0.5 ? NormalCdf(x) : 1.0 - NormalCdf(x);
    EXPECT_NEAR(back / (p < 0.5 ? p : 1.0 - p), 1.0, 1e-10) << p;
  }
  EXPECT_TRUE(std::isnan(NormalQuantile(0.0)));
  EXPECT_TRUE(std::isnan(NormalQuantile(1.0)));
}

TEST(CvarGaussian, HasCoefficient2Point0627AtEps095) {
  const double value = Eval("cvar_gaussian", TwoPoint(1.0, 2.0));
  EXPECT_NEAR((value - 1.0) / 2.0, 2.0627, 5e-5);
  EXPECT_NEAR((value - 1.0) / 2.0, NormalPdf(NormalQuantile(0.95)) / 0.05,
              1e-9);
}

// Reference-code defect 5: exp(erfinv(2a - 1))**2 in place of
// exp(erfinv(2a - 1)**2) makes the coefficient 0.779 at a = 0.95.
TEST(CvarGaussian, IsNotTheReferenceCodesMisplacedSquare) {
  const double a = 0.95;
  const double erfinv = NormalQuantile(a) / std::sqrt(2.0);
  const double defective =
      1.0 / (std::sqrt(2.0 * M_PI) * std::pow(std::exp(erfinv), 2)) / (1 - a);
  ASSERT_NEAR(defective, 0.779, 5e-4);
  const double coefficient = Eval("cvar_gaussian", TwoPoint(0.0, 1.0));
  EXPECT_NEAR(coefficient, 2.0627, 5e-5);
  EXPECT_GT(coefficient - defective, 1.2);
}

TEST(CvarGaussian, MatchesTheEmpiricalCvarOfAMillionGaussianSamples) {
  std::mt19937 rng(2024);
  const double mu = 3.0, sigma = 2.0;
  LossSamples s = RandomEqualWeightSamples(1000000, sigma, mu, &rng);
  const double empirical = ExactCvar(s.values, s.mean_weights, 0.95);
  // Standard error of the tail mean of 5e4 samples is about 0.01 sigma.
  EXPECT_NEAR(Eval("cvar_gaussian", TwoPoint(mu, sigma)), empirical, 0.06);
  EXPECT_NEAR(Eval("cvar_gaussian", s), empirical, 0.06);
  RiskOptions eps99;
  eps99.epsilon = 0.99;
  EXPECT_NEAR(Eval("cvar_gaussian", TwoPoint(mu, sigma), eps99),
              ExactCvar(s.values, s.mean_weights, 0.99), 0.12);
}

TEST(VarGaussian, IsTheGaussianQuantile) {
  EXPECT_NEAR(Eval("var_gaussian", TwoPoint(-1.0, 3.0)),
              -1.0 + 3.0 * 1.6448536269514722, 1e-9);
}

TEST(CvarMoment, HasCoefficientGamma4Point3589AtEps095) {
  EXPECT_NEAR(Eval("cvar_moment", TwoPoint(0.0, 1.0)), 4.3589, 5e-5);
}

TEST(DrCvarBound, AddsTheThetaTerm0Point4472ToTheMomentBound) {
  const LossSamples s = TwoPoint(0.5, 1.5);
  const double bound = Eval("dr_cvar_bound", s);
  EXPECT_NEAR(bound - Eval("cvar_moment", s), 0.4472, 5e-5);
  EXPECT_NEAR(bound, 0.5 + std::sqrt(19.0) * 1.5 + 0.1 * std::sqrt(20.0), 1e-9);
  RiskOptions no_radius;
  no_radius.theta = 0.0;
  EXPECT_NEAR(Eval("dr_cvar_bound", s, no_radius), Eval("cvar_moment", s),
              1e-12);
}

// The mean-sigma measures do not claim monotonicity, and rightly: raising
// the lower of two samples shrinks sigma faster than it raises the mean.
TEST(MeanSigmaMeasures, AreNotMonotoneAsTheirPropertiesSay) {
  const LossSamples low = EqualWeightSamples(Eigen::Vector2d(0.0, 1.0));
  const LossSamples raised = EqualWeightSamples(Eigen::Vector2d(0.9, 1.0));
  for (const char* name :
       {"var_gaussian", "cvar_gaussian", "cvar_moment", "dr_cvar_bound"}) {
    EXPECT_FALSE(CreateOrDie(name)->properties().monotone) << name;
    EXPECT_GT(Eval(name, low), Eval(name, raised)) << name;
  }
}

// A theta term does not scale with the loss, so the measures that add one
// claim homogeneity only at theta = 0 (the conformance suite checks claims).
TEST(RadiusMeasures, ClaimHomogeneityOnlyAtThetaZero) {
  RiskOptions no_radius;
  no_radius.theta = 0.0;
  for (const char* name :
       {"dr_cvar_bound", "dr_cvar_wasserstein1", "dr_cvar_wasserstein2"}) {
    EXPECT_TRUE(
        CreateOrDie(name, no_radius)->properties().positively_homogeneous)
        << name;
    EXPECT_FALSE(CreateOrDie(name)->properties().positively_homogeneous)
        << name;
  }
}

TEST(Mean, IsTheLossAtTheCentreSample) {
  LossSamples s = WeightedSamples(Eigen::Vector3d(4.0, -1.0, 7.0),
                                  Eigen::Vector3d(0.2, 0.4, 0.4));
  s.center = 2;
  EXPECT_EQ(Eval("mean", s), 7.0);
  EXPECT_NEAR(Eval("expected", s), 0.8 - 0.4 + 2.8, 1e-15);
}

// expected <= var_gaussian <= cvar_gaussian <= cvar_moment <= dr_cvar_bound
// and cvar_empirical <= dr_cvar_wasserstein2 <= dr_cvar_wasserstein1.
TEST(RiskMeasureOrdering, HoldsOnManyRandomSampleSets) {
  std::mt19937 rng(5);
  const std::vector<std::string> moment_chain = {"expected", "var_gaussian",
                                                 "cvar_gaussian", "cvar_moment",
                                                 "dr_cvar_bound"};
  const std::vector<std::string> empirical_chain = {
      "cvar_empirical", "dr_cvar_wasserstein2", "dr_cvar_wasserstein1"};
  for (double eps : {0.5, 0.8, 0.95, 0.99}) {
    for (double theta : {0.01, 0.1, 1.0}) {
      RiskOptions options;
      options.epsilon = eps;
      options.theta = theta;
      for (int trial = 0; trial < 10; ++trial) {
        std::vector<LossSamples> sets = {
            RandomUnscentedSamples(4, 1.0, &rng),
            RandomUnscentedSamples(8, 1e-2, &rng),
            RandomEqualWeightSamples(200, 1.0, 0.0, &rng)};
        for (const auto& s : sets) {
          for (const auto* chain : {&moment_chain, &empirical_chain}) {
            for (size_t k = 1; k < chain->size(); ++k) {
              const double lower = Eval((*chain)[k - 1], s, options);
              // Rounding in sums with unscented weights of about 1e4.
              const double tol =
                  1e-13 *
                  (1.0 + s.mean_weights.cwiseAbs().dot(s.values.cwiseAbs()));
              EXPECT_LE(lower, Eval((*chain)[k], s, options) + tol)
                  << (*chain)[k - 1] << " vs " << (*chain)[k] << " eps " << eps
                  << " theta " << theta;
            }
          }
        }
        // On an equal-weight set the moment bound covers the exact
        // Wasserstein value, up to the empirical smoothing.
        const LossSamples& mc = sets.back();
        EXPECT_LE(Eval("dr_cvar_wasserstein2", mc, options),
                  Eval("dr_cvar_bound", mc, options) +
                      options.cvar_smoothing / (8.0 * (1.0 - eps)));
      }
    }
  }
}

TEST(RiskOptions, RejectsBadFieldsNamingFieldAndValue) {
  std::string error;
  RiskOptions o;
  EXPECT_TRUE(o.IsValid(&error));
  o.epsilon = 1.0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("epsilon"), std::string::npos) << error;
  EXPECT_NE(error.find("1"), std::string::npos) << error;
  o = RiskOptions();
  o.theta = -0.5;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("theta"), std::string::npos) << error;
  EXPECT_NE(error.find("-0.5"), std::string::npos) << error;
  o = RiskOptions();
  o.sigma_smoothing = 0.0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("sigma_smoothing"), std::string::npos) << error;
  o = RiskOptions();
  o.cvar_smoothing = std::nan("");
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("cvar_smoothing"), std::string::npos) << error;
  EXPECT_FALSE(o.IsValid(nullptr));
}

TEST(RiskMeasureRegistry, ListsEveryBuiltIn) {
  const auto names = RiskMeasureNames();
  for (const char* name : {"mean", "expected", "var_gaussian", "cvar_gaussian",
                           "cvar_moment", "dr_cvar_bound", "cvar_empirical",
                           "dr_cvar_wasserstein1", "dr_cvar_wasserstein2"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end()) << name;
  }
}

TEST(RiskMeasureRegistry, CreateFailsWithAMessageForUnknownNamesAndBadOptions) {
  std::string error;
  EXPECT_EQ(CreateRiskMeasure("cvar_gausian", RiskOptions(), &error), nullptr);
  EXPECT_NE(error.find("cvar_gausian"), std::string::npos) << error;
  EXPECT_NE(error.find("cvar_gaussian"), std::string::npos) << error;
  RiskOptions bad;
  bad.epsilon = -0.1;
  EXPECT_EQ(CreateRiskMeasure("cvar_gaussian", bad, &error), nullptr);
  EXPECT_NE(error.find("epsilon"), std::string::npos) << error;
}

class ScaledMean final : public RiskMeasure {
 public:
  explicit ScaledMean(const RiskOptions&) {}
  std::string name() const override { return "test_scaled_mean"; }
  double Evaluate(const LossSamples& s, Eigen::VectorXd* g) const override {
    if (g) *g = s.mean_weights;
    return s.Mean();
  }
};

TEST(RiskMeasureRegistry, RegistersAClassOnceByName) {
  EXPECT_TRUE(RegisterRiskMeasureClass<ScaledMean>("test_scaled_mean_once"));
  EXPECT_FALSE(RegisterRiskMeasureClass<ScaledMean>("test_scaled_mean_once"));
  EXPECT_FALSE(RegisterRiskMeasureClass<ScaledMean>("cvar_gaussian"));
  EXPECT_NEAR(Eval("test_scaled_mean_once", TwoPoint(2.0, 1.0)), 2.0, 1e-15);
}

TEST(RiskMeasureDeathTest, AbortsOnMismatchedWeights) {
  auto rho = CreateOrDie("cvar_moment");
  LossSamples s = TwoPoint(0.0, 1.0);
  s.cov_weights.resize(3);
  EXPECT_DEATH(rho->Evaluate(s, nullptr), "cvar_moment");
}

}  // namespace
}  // namespace riskmpc
