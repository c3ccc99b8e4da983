// The exact Wasserstein DR-CVaR measures and the paper's bound (eq. 14)
// against laws Q built explicitly within W2 distance theta of P.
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
using testing::Wasserstein2;
using testing::WeightedSamples;

constexpr double kEps = 0.95;
constexpr double kTheta = 0.1;

double Smoothing(const RiskOptions& o) {
  return o.cvar_smoothing / (8.0 * (1.0 - o.epsilon));
}

TEST(DrCvarWasserstein, AddsTheWorstCaseShiftToTheEmpiricalCvar) {
  std::mt19937 rng(29);
  RiskOptions o;
  auto w1 = CreateOrDie("dr_cvar_wasserstein1", o);
  auto w2 = CreateOrDie("dr_cvar_wasserstein2", o);
  for (int trial = 0; trial < 20; ++trial) {
    const LossSamples s = testing::RandomEqualWeightSamples(37, 1.0, 0.0, &rng);
    const double cvar = ExactCvar(s.values, s.mean_weights, kEps);
    const double v1 = w1->Evaluate(s, nullptr) - kTheta / (1 - kEps);
    const double v2 = w2->Evaluate(s, nullptr) - kTheta / std::sqrt(1 - kEps);
    EXPECT_GE(v1, cvar - 1e-12);
    EXPECT_LE(v1, cvar + Smoothing(o) + 1e-12);
    EXPECT_NEAR(v1, v2, 1e-12);
  }
}

// Q = N(m', s'^2) with (m' - m)^2 + (s' - s)^2 = theta^2: for Gaussians the
// Gelbrich distance is W2 itself, so these laws lie on the ball.
TEST(DrCvarBound, BoundsTheCvarOfGaussiansOnTheGelbrichBall) {
  auto bound = CreateOrDie("dr_cvar_bound");
  const double c = NormalPdf(NormalQuantile(kEps)) / (1 - kEps);
  for (double m : {-2.0, 0.0, 1.5}) {
    for (double s : {0.0, 0.05, 1.0, 3.0}) {
      const LossSamples p = EqualWeightSamples(
          Eigen::Vector2d(m - s, m + s));  // N(m, s^2)'s moments
      const double b = bound->Evaluate(p, nullptr);
      for (int k = 0; k < 64; ++k) {
        const double phi = 2 * M_PI * k / 64;
        const double mq = m + kTheta * std::cos(phi);
        const double sq = s + kTheta * std::sin(phi);
        if (sq < 0) continue;
        EXPECT_LE(mq + c * sq, b) << m << " " << s << " " << phi;
      }
    }
  }
}

// Discrete P, and Q obtained by moving (and splitting) each atom of P with a
// transport plan of cost at most theta^2; W2(P, Q), computed exactly by the
// quantile coupling, is at most the plan's cost.
TEST(DrCvarBound, BoundsTheCvarOfDiscreteLawsMovedByExplicitTransport) {
  std::mt19937 rng(31);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.05, 1.0);
  RiskOptions o;
  auto bound = CreateOrDie("dr_cvar_bound", o);
  auto w2 = CreateOrDie("dr_cvar_wasserstein2", o);
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 2 + trial % 40;
    Eigen::VectorXd v(n), w(n);
    for (int i = 0; i < n; ++i) {
      v[i] = normal(rng) * (trial % 3 == 0 ? 0.01 : 1.0);
      w[i] = uniform(rng);
    }
    w /= w.sum();
    // Each atom splits in two pieces (fraction f) moved by t1 and t2.
    Eigen::VectorXd qv(2 * n), qw(2 * n);
    double cost = 0.0;
    for (int i = 0; i < n; ++i) {
      const double f = uniform(rng), t1 = normal(rng), t2 = normal(rng);
      qv[i] = t1;
      qv[n + i] = t2;
      qw[i] = w[i] * f;
      qw[n + i] = w[i] * (1 - f);
      cost += qw[i] * t1 * t1 + qw[n + i] * t2 * t2;
    }
    const double radius = kTheta * uniform(rng);
    qv *= radius / std::sqrt(cost);
    for (int i = 0; i < n; ++i) {
      qv[i] += v[i];
      qv[n + i] += v[i];
    }
    const double distance = Wasserstein2(v, w, qv, qw);
    ASSERT_LE(distance, radius * (1 + 1e-9));
    const LossSamples p = WeightedSamples(v, w);
    const double cvar_q = ExactCvar(qv, qw, kEps);
    EXPECT_LE(cvar_q, w2->Evaluate(p, nullptr) + 1e-12) << trial;
    EXPECT_LE(cvar_q, bound->Evaluate(p, nullptr) + 1e-12) << trial;
  }
}

// Shifting the worst 1 - eps share of P by theta / sqrt(1 - eps) costs
// exactly theta and raises the CVaR by exactly that shift: the sup is
// attained, and dr_cvar_wasserstein2 reports it.
TEST(DrCvarWasserstein2, IsAttainedByShiftingTheWorstShare) {
  std::mt19937 rng(37);
  RiskOptions o;
  auto w2 = CreateOrDie("dr_cvar_wasserstein2", o);
  const LossSamples p = testing::RandomEqualWeightSamples(200, 1.0, 0.0, &rng);
  const double shift = kTheta / std::sqrt(1 - kEps);
  Eigen::VectorXd qv = p.values;
  std::vector<int> order(200);
  for (int i = 0; i < 200; ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return p.values[a] > p.values[b]; });
  for (int k = 0; k < 10; ++k) qv[order[k]] += shift;  // 10 = 5 % of 200
  EXPECT_NEAR(Wasserstein2(p.values, p.mean_weights, qv, p.mean_weights),
              kTheta, 1e-12);
  const double cvar_p = ExactCvar(p.values, p.mean_weights, kEps);
  const double cvar_q = ExactCvar(qv, p.mean_weights, kEps);
  EXPECT_NEAR(cvar_q, cvar_p + shift, 1e-12);
  const double value = w2->Evaluate(p, nullptr);
  EXPECT_GE(value, cvar_q - 1e-12);
  EXPECT_LE(value, cvar_q + Smoothing(o) + 1e-12);
}

// The two-point law with mass eps at mu - sigma / gamma and 1 - eps at
// mu + gamma sigma attains the moment bound mu + gamma sigma; with the
// worst-share shift on top it attains eq. (14) itself.
TEST(DrCvarBound, EqualsTheExactDrCvarAtTheExtremalTwoPointLaw) {
  RiskOptions o;
  auto bound = CreateOrDie("dr_cvar_bound", o);
  auto w2 = CreateOrDie("dr_cvar_wasserstein2", o);
  const double gamma = std::sqrt(kEps / (1 - kEps));
  for (double mu : {-1.0, 0.3}) {
    for (double sigma : {0.5, 2.0}) {
      const Eigen::Vector2d v(mu - sigma / gamma, mu + gamma * sigma);
      const Eigen::Vector2d w(kEps, 1 - kEps);
      const LossSamples p = WeightedSamples(v, w);
      ASSERT_NEAR(p.Mean(), mu, 1e-12);
      ASSERT_NEAR(p.Variance(), sigma * sigma, 1e-12);
      const double exact_bound =
          mu + gamma * sigma + kTheta * std::sqrt(1 + gamma * gamma);
      const Eigen::Vector2d qv(v[0], v[1] + kTheta / std::sqrt(1 - kEps));
      EXPECT_NEAR(Wasserstein2(v, w, qv, w), kTheta, 1e-12);
      EXPECT_NEAR(ExactCvar(qv, w, kEps), exact_bound, 1e-12);
      EXPECT_NEAR(bound->Evaluate(p, nullptr), exact_bound, 1e-9);
      EXPECT_NEAR(w2->Evaluate(p, nullptr), exact_bound, Smoothing(o) + 1e-12);
    }
  }
}

}  // namespace
}  // namespace riskmpc
