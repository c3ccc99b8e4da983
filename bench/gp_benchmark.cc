// Gaussian-process micro-benchmarks: fit, hyperparameter learning, sliding
// window update, prediction with and without Jacobians (d = 6), the 4-output
// residual model, batch prediction (compared with scikit-learn by
// scripts/compare_sklearn_gp.py), and the sparse GP at M = 2000.
//
//   ./gp_benchmark --benchmark_filter=BM_GpPredictJacobians
#include <benchmark/benchmark.h>

#include <cmath>

#include "riskmpc/learning/gaussian_process.h"
#include "riskmpc/learning/gp_residual_model.h"
#include "riskmpc/learning/hyperparameter_fit.h"
#include "riskmpc/learning/sparse_gp.h"

namespace riskmpc {
namespace {

constexpr int kDim = 6;

// Deterministic data, reproduced formula for formula by
// scripts/compare_sklearn_gp.py so both sides time the same problem.
Matrix Inputs(int m) {
  Matrix x(m, kDim);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < kDim; ++j) {
      x(i, j) = 2.0 * std::sin(1.7 * (i + 1) * (j + 1) + 0.3 * j);
    }
  }
  return x;
}
Matrix Targets(const Matrix& x) {
  Matrix y(x.rows(), 1);
  for (int i = 0; i < x.rows(); ++i) {
    y(i, 0) = 0.1 * std::cos(3.0 * x(i, 0));
    for (int j = 0; j < kDim; ++j) y(i, 0) += std::sin(x(i, j));
  }
  return y;
}
Matrix Queries(int b) {
  Matrix q(b, kDim);
  for (int i = 0; i < b; ++i) {
    for (int j = 0; j < kDim; ++j) {
      q(i, j) = 2.0 * std::sin(0.37 * (i + 1) * (j + 2) + 1.1);
    }
  }
  return q;
}
GpHyperparameters Hyper() {
  GpHyperparameters h = GpHyperparameters::Default(kDim);
  h.noise_variance = 0.01;
  return h;
}
GaussianProcess::Options RawOptions() {
  GaussianProcess::Options o;  // as scikit-learn: no standardisation
  o.standardize_inputs = false;
  o.standardize_outputs = false;
  return o;
}

void BM_GpFit(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  const Matrix x = Inputs(m), y = Targets(x);
  GaussianProcess gp;
  for (auto _ : state) {
    benchmark::DoNotOptimize(gp.Fit(x, y, {Hyper()}, nullptr));
  }
}
BENCHMARK(BM_GpFit)
    ->ArgName("M")
    ->Arg(25)
    ->Arg(50)
    ->Arg(100)
    ->Arg(200)
    ->Arg(500)
    ->Unit(benchmark::kMicrosecond);

void BM_GpLearnHyperparameters(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  const Matrix x = Inputs(m), y = Targets(x);
  HyperparameterFitOptions options;
  options.num_restarts = 0;  // one L-BFGS run from the default start
  GpHyperparameters learned;
  for (auto _ : state) {
    benchmark::DoNotOptimize(LearnHyperparameters(
        x, y, GpHyperparameters::Default(kDim), options, &learned, nullptr));
  }
}
BENCHMARK(BM_GpLearnHyperparameters)
    ->ArgName("M")
    ->Arg(25)
    ->Arg(50)
    ->Arg(100)
    ->Unit(benchmark::kMicrosecond);

void BM_GpWindowUpdate(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  const int pool = 256;
  const Matrix x = Inputs(m + pool), y = Targets(x);
  GaussianProcess::Options options;
  options.window_size = m;
  GaussianProcess gp(options);
  gp.Fit(x.topRows(m), y.topRows(m), {Hyper()}, nullptr);
  const Matrix xt = x.bottomRows(pool).transpose();
  int next = 0;
  GpFitReport report;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        gp.Slide(xt.col(next).data(), &y(m + next, 0), &report));
    next = (next + 1) % pool;
  }
}
BENCHMARK(BM_GpWindowUpdate)
    ->ArgName("M")
    ->Arg(25)
    ->Arg(50)
    ->Arg(100)
    ->Arg(200)
    ->Arg(500)
    ->Unit(benchmark::kMicrosecond);

void PredictLoop(benchmark::State& state, bool jacobians) {
  const int m = static_cast<int>(state.range(0));
  const Matrix x = Inputs(m), y = Targets(x);
  GaussianProcess gp;
  gp.Fit(x, y, {Hyper()}, nullptr);
  const Matrix q = Queries(64).transpose();
  int next = 0;
  double mean, var, dmean[kDim], dvar[kDim];
  for (auto _ : state) {
    gp.Predict(q.col(next).data(), &mean, &var, jacobians ? dmean : nullptr,
               jacobians ? dvar : nullptr);
    benchmark::DoNotOptimize(mean);
    benchmark::DoNotOptimize(var);
    benchmark::ClobberMemory();
    next = (next + 1) & 63;
  }
}
void BM_GpPredict(benchmark::State& state) { PredictLoop(state, false); }
void BM_GpPredictJacobians(benchmark::State& state) {
  PredictLoop(state, true);
}
BENCHMARK(BM_GpPredict)
    ->ArgName("M")
    ->Arg(25)
    ->Arg(50)
    ->Arg(100)
    ->Arg(200)
    ->Arg(500)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_GpPredictJacobians)
    ->ArgName("M")
    ->Arg(25)
    ->Arg(50)
    ->Arg(100)
    ->Arg(200)
    ->Arg(500)
    ->Unit(benchmark::kMicrosecond);

// The ego residual model: 4 outputs, mean + variance + both Jacobians w.r.t.
// the 6 inputs; one GP per output (the default) or shared hyperparameters.
void BM_GpResidualModelPredict(benchmark::State& state) {
  const int m = 50;
  const Matrix x = Inputs(m);
  Matrix y(m, 4);
  for (int o = 0; o < 4; ++o) y.col(o) = Targets(x * (1.0 + 0.1 * o));
  GpResidualModel::Options options;
  options.gp.share_hyperparameters = state.range(0) != 0;
  GpResidualModel model(options);
  model.Fit(GpDataset{x, y}, false, nullptr);
  const Matrix q = Queries(64).transpose();
  int next = 0;
  double mean[4], var[4], dmean[24], dvar[24];
  for (auto _ : state) {
    model.Predict(q.col(next).data(), mean, var, dmean, dvar);
    benchmark::DoNotOptimize(mean);
    benchmark::DoNotOptimize(dvar);
    benchmark::ClobberMemory();
    next = (next + 1) & 63;
  }
}
BENCHMARK(BM_GpResidualModelPredict)
    ->ArgName("shared")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMicrosecond);

// Mean and variance for a batch of B inputs, M = 50 (as scikit-learn's
// predict(X, return_std=True) in scripts/compare_sklearn_gp.py).
void BM_GpPredictBatch(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  const int b = static_cast<int>(state.range(1));
  const Matrix x = Inputs(m), y = Targets(x), q = Queries(b);
  GaussianProcess gp(RawOptions());
  gp.Fit(x, y, {Hyper()}, nullptr);
  Matrix mean, var;
  for (auto _ : state) {
    benchmark::DoNotOptimize(gp.PredictBatch(q, &mean, &var));
  }
}
BENCHMARK(BM_GpPredictBatch)
    ->ArgNames({"M", "B"})
    ->ArgsProduct({{50}, {1, 13, 100, 1000}})
    ->Unit(benchmark::kMicrosecond);

// The batch's mean alone: the kernel rows and the dot products, without the
// variance's triangular solves (the split of BM_GpPredictBatch's time).
void BM_GpBatchMeanOnly(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  const int b = static_cast<int>(state.range(1));
  const Matrix x = Inputs(m), y = Targets(x), q = Queries(b);
  GaussianProcess gp(RawOptions());
  gp.Fit(x, y, {Hyper()}, nullptr);
  Matrix mean;
  for (auto _ : state) {
    benchmark::DoNotOptimize(gp.PredictBatch(q, &mean, nullptr));
  }
}
BENCHMARK(BM_GpBatchMeanOnly)
    ->ArgNames({"M", "B"})
    ->ArgsProduct({{50}, {100}})
    ->Unit(benchmark::kMicrosecond);

// The same batch one point at a time with the allocation-free Predict.
void BM_GpPredictBatchPointwise(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  const int b = static_cast<int>(state.range(1));
  const Matrix x = Inputs(m), y = Targets(x), q = Queries(b).transpose();
  GaussianProcess gp(RawOptions());
  gp.Fit(x, y, {Hyper()}, nullptr);
  Vector mean(b), var(b);
  for (auto _ : state) {
    for (int i = 0; i < b; ++i) {
      gp.Predict(q.col(i).data(), &mean(i), &var(i), nullptr, nullptr);
    }
    benchmark::DoNotOptimize(mean.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_GpPredictBatchPointwise)
    ->ArgNames({"M", "B"})
    ->ArgsProduct({{50}, {1, 13, 100, 1000}})
    ->Unit(benchmark::kMicrosecond);

void BM_SparseGpFit(benchmark::State& state) {
  const int n = 2000, m = static_cast<int>(state.range(0));
  const Matrix x = Inputs(n), y = Targets(x);
  SparseGp::Options options;
  options.num_inducing = m;
  SparseGp gp(options);
  for (auto _ : state) {
    benchmark::DoNotOptimize(gp.Fit(x, y, Hyper(), nullptr));
  }
}
BENCHMARK(BM_SparseGpFit)
    ->ArgName("m")
    ->Arg(20)
    ->Arg(50)
    ->Unit(benchmark::kMicrosecond);

void BM_SparseGpPredictJacobians(benchmark::State& state) {
  const int n = 2000, m = static_cast<int>(state.range(0));
  const Matrix x = Inputs(n), y = Targets(x);
  SparseGp::Options options;
  options.num_inducing = m;
  SparseGp gp(options);
  gp.Fit(x, y, Hyper(), nullptr);
  const Matrix q = Queries(64).transpose();
  int next = 0;
  double mean, var, dmean[kDim], dvar[kDim];
  for (auto _ : state) {
    gp.Predict(q.col(next).data(), &mean, &var, dmean, dvar);
    benchmark::DoNotOptimize(mean);
    benchmark::DoNotOptimize(dvar);
    benchmark::ClobberMemory();
    next = (next + 1) & 63;
  }
}
BENCHMARK(BM_SparseGpPredictJacobians)
    ->ArgName("m")
    ->Arg(20)
    ->Arg(50)
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace riskmpc

BENCHMARK_MAIN();
