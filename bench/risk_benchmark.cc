// Value and gradient of each risk measure on sample sets of 9 (UT, n = 4,
// alpha = 1e-2 as in the paper's code), 15 (UT, n = 7) and 1000 (Monte
// Carlo) points, and the autodiff adapter on the same sets.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <string>

#include "riskmpc/risk/autodiff_risk_measure.h"
#include "riskmpc/risk/risk_measure.h"

namespace riskmpc {
namespace {

// Odd sizes up to 17 get unscented weights for n = (size - 1) / 2, others
// equal weights; the values are a fixed pseudo-random draw.
LossSamples MakeSamples(int size) {
  std::mt19937 rng(1);
  std::normal_distribution<double> normal;
  LossSamples s;
  s.values.resize(size);
  for (int i = 0; i < size; ++i) s.values[i] = 2.0 + normal(rng);
  if (size % 2 == 1 && size <= 17) {
    const int n = (size - 1) / 2;
    const double alpha = 1e-2, lambda = alpha * alpha * n - n;
    s.mean_weights.setConstant(size, 0.5 / (n + lambda));
    s.cov_weights = s.mean_weights;
    s.mean_weights[0] = lambda / (n + lambda);
    s.cov_weights[0] = s.mean_weights[0] + 3.0 - alpha * alpha;
    // Unscented points sit close together when alpha is small.
    s.values.tail(size - 1) =
        s.values[0] + 1e-2 * (s.values.tail(size - 1).array() - 2.0);
  } else {
    s.mean_weights.setConstant(size, 1.0 / size);
    s.cov_weights = s.mean_weights;
  }
  s.center = 0;
  return s;
}

void RunEvaluate(benchmark::State& state, const RiskMeasure& rho) {
  const LossSamples samples = MakeSamples(static_cast<int>(state.range(0)));
  const bool with_gradient = state.range(1) != 0;
  Eigen::VectorXd gradient(samples.size());
  for (auto _ : state) {
    double value = rho.Evaluate(samples, with_gradient ? &gradient : nullptr);
    benchmark::DoNotOptimize(value);
    benchmark::DoNotOptimize(gradient.data());
  }
}

void BM_RiskMeasureEvaluate(benchmark::State& state, const char* name) {
  std::string error;
  auto rho = CreateRiskMeasure(name, RiskOptions(), &error);
  if (rho == nullptr) {
    state.SkipWithError(error.c_str());
    return;
  }
  RunEvaluate(state, *rho);
}

struct MomentBound {
  explicit MomentBound(const RiskOptions& o)
      : gamma(std::sqrt(o.epsilon / (1 - o.epsilon))) {}
  template <typename T>
  T operator()(const LossSamples& s, const T* values) const {
    using std::sqrt;
    T mean(0.0), var(0.0);
    for (int i = 0; i < s.size(); ++i) mean += s.mean_weights[i] * values[i];
    for (int i = 0; i < s.size(); ++i) {
      var += s.cov_weights[i] * (values[i] - mean) * (values[i] - mean);
    }
    return mean + gamma * sqrt(0.5 * (var + sqrt(var * var + 1e-12)));
  }
  double gamma;
};

template <int kStride>
void BM_AutoDiffMomentBound(benchmark::State& state) {
  const RiskOptions options;
  AutoDiffRiskMeasure<MomentBound, kStride> rho("moment_bound",
                                                MomentBound(options));
  RunEvaluate(state, rho);
}

#define RISKMPC_RISK_BENCH(name)                         \
  BENCHMARK_CAPTURE(BM_RiskMeasureEvaluate, name, #name) \
      ->ArgNames({"samples", "gradient"})                \
      ->ArgsProduct({{9, 15, 1000}, {0, 1}})             \
      ->Unit(benchmark::kMicrosecond)

RISKMPC_RISK_BENCH(mean);
RISKMPC_RISK_BENCH(expected);
RISKMPC_RISK_BENCH(var_gaussian);
RISKMPC_RISK_BENCH(cvar_gaussian);
RISKMPC_RISK_BENCH(cvar_moment);
RISKMPC_RISK_BENCH(dr_cvar_bound);
RISKMPC_RISK_BENCH(cvar_empirical);
RISKMPC_RISK_BENCH(dr_cvar_wasserstein1);
RISKMPC_RISK_BENCH(dr_cvar_wasserstein2);

BENCHMARK_TEMPLATE(BM_AutoDiffMomentBound, 8)
    ->ArgNames({"samples", "gradient"})
    ->ArgsProduct({{9, 15, 1000}, {1}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_AutoDiffMomentBound, 32)
    ->ArgNames({"samples", "gradient"})
    ->ArgsProduct({{9, 15, 1000}, {1}})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace riskmpc

BENCHMARK_MAIN();
