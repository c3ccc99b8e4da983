// Cost of one K = 30 horizon per propagator, with and without control
// sensitivities, on the kinematic bicycle with an RBF-sum residual of M = 50
// centres (the cost profile of an exact GP with M = 50) and one obstacle.
//
//   propagation_benchmark                      # timings
//   propagation_benchmark --accuracy_table     # errors at k = 30 against a
//                                              # 10^5-particle Monte Carlo
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "../tests/propagation/test_models.h"
#include "riskmpc/core/kinematic_bicycle.h"
#include "riskmpc/core/safety_loss.h"
#include "riskmpc/propagation/propagator.h"

namespace riskmpc {
namespace {

constexpr int kHorizon = 30;

// The fixed instance: ego from the origin at 5 m/s with a gentle weave, an
// obstacle ahead in the next lane, forecast once by the unscented transform.
struct Instance {
  KinematicBicycleModel nominal;
  testing_models::RbfSumResidual residual =
      testing_models::MakeBicycleResidual(50, 7);
  testing_models::ConstantVelocityTransition transition;
  SafetyLoss loss{5.0};
  PropagationProblem problem;
  Eigen::MatrixX2d controls;

  Instance() {
    problem.nominal = &nominal;
    problem.residual = &residual;
    problem.loss = &loss;
    problem.x0 << 0.0, 0.0, 0.0, 5.0;
    problem.horizon = kHorizon;
    controls.resize(kHorizon, 2);
    for (int k = 0; k < kHorizon; ++k) {
      controls(k, 0) = 0.2 * std::cos(0.2 * k);
      controls(k, 1) = 0.04 * std::sin(0.25 * k);
    }
    std::string error;
    auto ut = CreatePropagator("ut", PropagatorOptions(), &error);
    ObstacleForecast fc;
    if (!ut->ForecastObstacle(transition, ObstacleState(10.0, 3.0, 0.0, 3.0),
                              kHorizon, &fc, &error)) {
      std::fprintf(stderr, "forecast failed: %s\n", error.c_str());
      std::abort();
    }
    problem.obstacles.push_back(fc);
  }
};

const Instance& GetInstance() {
  static const Instance* instance = new Instance();
  return *instance;
}

void RunHorizon(benchmark::State& state, const std::string& name,
                int particles) {
  const Instance& in = GetInstance();
  PropagatorOptions options;
  options.mc_particles = particles;
  std::string error;
  auto prop = CreatePropagator(name, options, &error);
  const bool sens = state.range(0) != 0;
  Propagation out;
  if (!prop || !prop->Propagate(in.problem, in.controls, sens, &out, &error)) {
    state.SkipWithError(error.c_str());
    return;
  }
  for (auto _ : state) {
    prop->Propagate(in.problem, in.controls, sens, &out, &error);
    benchmark::DoNotOptimize(out.stages.back().mean.data());
  }
}

void BM_UnscentedHorizon(benchmark::State& state) {
  RunHorizon(state, "ut", 2);
}
void BM_LinearizationHorizon(benchmark::State& state) {
  RunHorizon(state, "linearization", 2);
}
void BM_MonteCarloHorizon(benchmark::State& state) {
  RunHorizon(state, "montecarlo", static_cast<int>(state.range(1)));
}

void BM_ForecastObstacle(benchmark::State& state) {
  const Instance& in = GetInstance();
  const char* names[] = {"ut", "linearization", "montecarlo"};
  std::string error;
  auto prop =
      CreatePropagator(names[state.range(0)], PropagatorOptions(), &error);
  ObstacleForecast fc;
  for (auto _ : state) {
    prop->ForecastObstacle(in.transition, ObstacleState(10.0, 3.0, 0.0, 3.0),
                           kHorizon, &fc, &error);
    benchmark::DoNotOptimize(fc.means.back().data());
  }
}

BENCHMARK(BM_UnscentedHorizon)
    ->ArgNames({"sens"})
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LinearizationHorizon)
    ->ArgNames({"sens"})
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MonteCarloHorizon)
    ->ArgNames({"sens", "N"})
    ->ArgsProduct({{0, 1}, {50, 200, 1000}})
    ->Unit(benchmark::kMicrosecond);
// 0 = ut, 1 = linearization, 2 = montecarlo (N = 200).
BENCHMARK(BM_ForecastObstacle)
    ->ArgNames({"plugin"})
    ->DenseRange(0, 2)
    ->Unit(benchmark::kMicrosecond);

// Errors at k = K of each plugin against a long Monte Carlo, and the time
// of one horizon with sensitivities: the table in docs/propagation.md.
int AccuracyTable(int reference_particles) {
  const Instance& in = GetInstance();
  std::string error;
  PropagatorOptions ref_options;
  ref_options.mc_particles = reference_particles;
  ref_options.mc_seed = 20261213;
  auto reference = CreatePropagator("montecarlo", ref_options, &error);
  Propagation ref;
  const auto t0 = std::chrono::steady_clock::now();
  if (!reference->Propagate(in.problem, in.controls, false, &ref, &error)) {
    std::fprintf(stderr, "reference failed: %s\n", error.c_str());
    return 1;
  }
  const double ref_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  const StagePrediction& rk = ref.stages[kHorizon];
  const double ref_loss_mean = rk.losses[0].Mean();
  const double ref_loss_sd = std::sqrt(rk.losses[0].Variance());
  std::printf(
      "reference: Monte Carlo, %d particles, %.1f s; k = %d: mean = [%.4f "
      "%.4f %.4f %.4f], sd = [%.4f %.4f %.4f %.4f], loss mean %.4f sd %.4f\n\n",
      reference_particles, ref_seconds, kHorizon, rk.mean[0], rk.mean[1],
      rk.mean[2], rk.mean[3], std::sqrt(rk.covariance(0, 0)),
      std::sqrt(rk.covariance(1, 1)), std::sqrt(rk.covariance(2, 2)),
      std::sqrt(rk.covariance(3, 3)), ref_loss_mean, ref_loss_sd);
  std::printf(
      "| plugin | mean error (m) | cov error (rel. Frobenius) | loss mean "
      "error | loss sd error | time with sens. (us) |\n");
  std::printf("|---|---|---|---|---|---|\n");

  struct Row {
    std::string label, name;
    PropagatorOptions options;
    int seeds;
  };
  std::vector<Row> rows;
  PropagatorOptions o;
  rows.push_back({"ut (scaled, alpha 1)", "ut", o, 1});
  o.ut_alpha = 1e-2;
  rows.push_back({"ut (scaled, alpha 1e-2)", "ut", o, 1});
  o = PropagatorOptions();
  o.ut_point_set = "cubature";
  rows.push_back({"ut (cubature)", "ut", o, 1});
  o = PropagatorOptions();
  rows.push_back({"linearization", "linearization", o, 1});
  for (int n : {50, 200, 1000}) {
    o = PropagatorOptions();
    o.mc_particles = n;
    rows.push_back({"montecarlo N = " + std::to_string(n) + " (RMS, 10 seeds)",
                    "montecarlo", o, 10});
  }
  for (const Row& row : rows) {
    double e_mean = 0, e_cov = 0, e_lm = 0, e_ls = 0, us = 0;
    for (int s = 0; s < row.seeds; ++s) {
      PropagatorOptions opt = row.options;
      opt.mc_seed = 1 + s;
      auto prop = CreatePropagator(row.name, opt, &error);
      Propagation out;
      if (!prop->Propagate(in.problem, in.controls, false, &out, &error)) {
        std::fprintf(stderr, "%s failed: %s\n", row.label.c_str(),
                     error.c_str());
        return 1;
      }
      const StagePrediction& st = out.stages[kHorizon];
      e_mean += (st.mean.head<2>() - rk.mean.head<2>()).squaredNorm();
      e_cov += std::pow(
          (st.covariance - rk.covariance).norm() / rk.covariance.norm(), 2);
      e_lm += std::pow(st.losses[0].Mean() - ref_loss_mean, 2);
      e_ls += std::pow(
          std::sqrt(std::max(0.0, st.losses[0].Variance())) - ref_loss_sd, 2);
      // Time with sensitivities, best of a few runs.
      double best = 1e30;
      for (int r = 0; r < 5; ++r) {
        const auto a = std::chrono::steady_clock::now();
        prop->Propagate(in.problem, in.controls, true, &out, &error);
        best = std::min(best, std::chrono::duration<double>(
                                  std::chrono::steady_clock::now() - a)
                                  .count());
      }
      us += best * 1e6;
    }
    const double n = row.seeds;
    std::printf("| %s | %.2e | %.2e | %.2e | %.2e | %.0f |\n",
                row.label.c_str(), std::sqrt(e_mean / n), std::sqrt(e_cov / n),
                std::sqrt(e_lm / n), std::sqrt(e_ls / n), us / n);
  }
  return 0;
}

}  // namespace
}  // namespace riskmpc

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--accuracy_table") == 0) {
      int particles = 100000;
      if (i + 1 < argc) particles = std::atoi(argv[i + 1]);
      return riskmpc::AccuracyTable(particles > 1 ? particles : 100000);
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
