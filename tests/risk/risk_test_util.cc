#include "risk_test_util.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <numeric>
#include <utility>

namespace riskmpc {
namespace testing {
namespace {

// (value, weight) pairs sorted by value.
std::vector<std::pair<double, double>> SortedAtoms(const Eigen::VectorXd& v,
                                                   const Eigen::VectorXd& w) {
  std::vector<std::pair<double, double>> atoms(v.size());
  for (int i = 0; i < v.size(); ++i) atoms[i] = {v[i], w[i]};
  std::sort(atoms.begin(), atoms.end());
  return atoms;
}

}  // namespace

LossSamples EqualWeightSamples(const Eigen::VectorXd& values) {
  const int n = static_cast<int>(values.size());
  return WeightedSamples(values, Eigen::VectorXd::Constant(n, 1.0 / n));
}

LossSamples WeightedSamples(const Eigen::VectorXd& values,
                            const Eigen::VectorXd& weights) {
  LossSamples s;
  s.values = values;
  s.mean_weights = weights;
  s.cov_weights = weights;
  s.center = 0;
  return s;
}

LossSamples RandomEqualWeightSamples(int n, double scale, double offset,
                                     std::mt19937* rng) {
  std::normal_distribution<double> normal;
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = offset + scale * normal(*rng);
  return EqualWeightSamples(v);
}

LossSamples RandomUnscentedSamples(int n, double alpha, std::mt19937* rng) {
  std::normal_distribution<double> normal;
  Eigen::VectorXd mean(n);
  Eigen::MatrixXd factor(n, n), quad(n, n);
  Eigen::VectorXd lin(n);
  for (int i = 0; i < n; ++i) {
    mean[i] = normal(*rng);
    lin[i] = normal(*rng);
    for (int j = 0; j < n; ++j) {
      factor(i, j) = 0.5 * normal(*rng);
      quad(i, j) = normal(*rng);
    }
  }
  const Eigen::MatrixXd cov =
      factor * factor.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd root = cov.llt().matrixL();
  const double kappa = 0.0, beta = 2.0;
  const double lambda = alpha * alpha * (n + kappa) - n;
  const double spread = std::sqrt(n + lambda);
  auto loss = [&](const Eigen::VectorXd& z) {
    return 4.0 - z.dot(quad * z) / n + lin.dot(z);
  };
  LossSamples s;
  s.values.resize(2 * n + 1);
  s.mean_weights.setConstant(2 * n + 1, 1.0 / (2.0 * (n + lambda)));
  s.cov_weights = s.mean_weights;
  s.mean_weights[0] = lambda / (n + lambda);
  s.cov_weights[0] = s.mean_weights[0] + 1.0 - alpha * alpha + beta;
  s.values[0] = loss(mean);
  for (int i = 0; i < n; ++i) {
    s.values[1 + i] = loss(mean + spread * root.col(i));
    s.values[1 + n + i] = loss(mean - spread * root.col(i));
  }
  s.center = 0;
  return s;
}

double ExactCvar(const Eigen::VectorXd& values, const Eigen::VectorXd& weights,
                 double epsilon) {
  auto atoms = SortedAtoms(values, weights);
  const double tail = 1.0 - epsilon;
  double mass = 0.0, sum = 0.0;
  for (auto it = atoms.rbegin(); it != atoms.rend() && mass < tail; ++it) {
    const double take = std::min(it->second, tail - mass);
    sum += take * it->first;
    mass += take;
  }
  return sum / tail;
}

double Wasserstein2(const Eigen::VectorXd& values_p,
                    const Eigen::VectorXd& weights_p,
                    const Eigen::VectorXd& values_q,
                    const Eigen::VectorXd& weights_q) {
  const auto p = SortedAtoms(values_p, weights_p);
  const auto q = SortedAtoms(values_q, weights_q);
  // Walk both quantile functions over u in [0, 1]; each is constant between
  // its cumulative weights.
  size_t i = 0, j = 0;
  double left_p = p[0].second, left_q = q[0].second, cost = 0.0;
  while (i < p.size() && j < q.size()) {
    const double du = std::min(left_p, left_q);
    const double d = p[i].first - q[j].first;
    cost += du * d * d;
    left_p -= du;
    left_q -= du;
    if (left_p <= 1e-15 && ++i < p.size()) left_p += p[i].second;
    if (left_q <= 1e-15 && ++j < q.size()) left_q += q[j].second;
  }
  return std::sqrt(cost);
}

double RichardsonDerivative(const std::function<double(double)>& f, double x,
                            double step) {
  // Central differences at h, h/2, h/4 combined to cancel the h^2 and h^4
  // error terms: unscented weights of about 1e4 make the loss statistics so
  // curved that plain central differences are off in the third digit.
  auto central = [&](double h) { return (f(x + h) - f(x - h)) / (2.0 * h); };
  const double d1 = central(step), d2 = central(0.5 * step),
               d4 = central(0.25 * step);
  const double r1 = (4.0 * d2 - d1) / 3.0, r2 = (4.0 * d4 - d2) / 3.0;
  return (16.0 * r2 - r1) / 15.0;
}

Eigen::VectorXd CentralDifferences(const RiskMeasure& rho,
                                   const LossSamples& samples, double step) {
  LossSamples s = samples;
  Eigen::VectorXd g(s.size());
  for (int i = 0; i < s.size(); ++i) {
    const double v = samples.values[i];
    g[i] = RichardsonDerivative(
        [&](double x) {
          s.values[i] = x;
          return rho.Evaluate(s, nullptr);
        },
        v, step * std::max(1.0, std::abs(v)));
    s.values[i] = v;
  }
  return g;
}

std::unique_ptr<RiskMeasure> CreateOrDie(const std::string& name,
                                         const RiskOptions& options) {
  std::string error;
  auto rho = CreateRiskMeasure(name, options, &error);
  EXPECT_NE(rho, nullptr) << error;
  if (rho == nullptr) std::abort();
  return rho;
}

}  // namespace testing
}  // namespace riskmpc
