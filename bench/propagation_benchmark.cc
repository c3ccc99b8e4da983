// Cost of one K = 30 horizon per propagator, with and without control
// sensitivities, on the kinematic bicycle with learned models: the ego
// residual GP (GpResidualModel) fitted on M = 50 transitions of the true
// plant (VehiclePlant) against the nominal bicycle, and one obstacle forecast
// through a GpTransitionModel fitted on M = 50 of its transitions.
//
//   propagation_benchmark                       # timings
//   propagation_benchmark --accuracy_table [N]  # errors at k = 10 and 30
//                                               # against an N-particle Monte
//                                               # Carlo (default 10^6)
#include <benchmark/benchmark.h>
#include <time.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "riskmpc/core/kinematic_bicycle.h"
#include "riskmpc/core/safety_loss.h"
#include "riskmpc/core/vehicle_plant.h"
#include "riskmpc/learning/gp_dataset.h"
#include "riskmpc/learning/gp_residual_model.h"
#include "riskmpc/learning/gp_transition_model.h"
#include "riskmpc/propagation/propagator.h"

namespace riskmpc {
namespace {

constexpr int kHorizon = 30;
constexpr int kWindow = 50;  // M, the paper's window
constexpr double kTs = 0.1;

[[noreturn]] void Die(const std::string& what) {
  std::fprintf(stderr, "propagation_benchmark: %s\n", what.c_str());
  std::abort();
}

// The fixed instance: the ego from the origin at 5 m/s with a gentle weave,
// an obstacle ahead in the next lane; both models learned from M = 50
// transitions, the obstacle forecast once by the unscented transform.
struct Instance {
  KinematicBicycleModel nominal;
  GpResidualModel residual;
  GpTransitionModel transition;
  ObstacleState xi0;
  SafetyLoss loss{5.0};
  PropagationProblem problem;
  Eigen::MatrixX2d controls;

  Instance() {
    // Ego data: the plant from the same start, driven by a wider weave than
    // the benchmark controls, so the horizon stays near the data (the fit
    // sees positions, heading, speed and both inputs).
    VehiclePlant plant;
    plant.Reset(EgoState(0.0, 0.0, 0.0, 5.0));
    std::vector<EgoState> xs{plant.Observe()};
    std::vector<Input> us;
    for (int t = 0; t < kWindow; ++t) {
      const Input u(0.3 * std::sin(0.15 * t + 0.5), 0.06 * std::sin(0.2 * t));
      plant.Step(u, kTs);
      us.push_back(u);
      xs.push_back(plant.Observe());
    }
    std::string error;
    GpDataset ego;
    if (!BuildResidualDataset(xs, us, nominal, kWindow, &ego, &error)) {
      Die(error);
    }
    GpFitReport report;
    if (!residual.Fit(ego, true, &report)) Die(report.message);

    // Obstacle data: its last M transitions, a car along a straight lane at
    // about 3 m/s with the speed noise of the shipped scenarios (correlated,
    // std 0.2 m/s, correlation time 2 s), ending where the forecast starts.
    std::vector<ObstacleState> obs;
    std::mt19937_64 rng(20261213);
    std::normal_distribution<double> normal(0.0, 1.0);
    const double decay = std::exp(-kTs / 2.0);
    double speed_noise = 0.2 * normal(rng);
    ObstacleState xi(0.0, 0.0, 0.0, 3.0);
    for (int t = 0; t <= kWindow; ++t) {
      xi[3] = 3.0 + speed_noise;
      speed_noise = decay * speed_noise +
                    0.2 * std::sqrt(1.0 - decay * decay) * normal(rng);
      obs.push_back(xi);
      xi[0] += kTs * xi[3] * std::cos(xi[2]);
      xi[1] += kTs * xi[3] * std::sin(xi[2]);
    }
    const Eigen::Vector2d shift =
        Eigen::Vector2d(10.0, 3.0) - obs.back().head<2>();
    for (ObstacleState& o : obs) o.head<2>() += shift;
    xi0 = obs.back();
    GpDataset env;
    if (!BuildObstacleDataset(obs, ObstacleTarget::kIncrement, kWindow, &env,
                              &error)) {
      Die(error);
    }
    if (!transition.Fit(env, true, &report)) Die(report.message);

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
    auto ut = CreatePropagator("ut", PropagatorOptions(), &error);
    ObstacleForecast fc;
    if (!ut->ForecastObstacle(transition, xi0, kHorizon, &fc, &error)) {
      Die("forecast failed: " + error);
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
    prop->ForecastObstacle(in.transition, in.xi0, kHorizon, &fc, &error);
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

// ---- Accuracy table (docs/propagation.md).

// Stages at which errors are reported.
constexpr int kReportStages[] = {10, kHorizon};
constexpr int kNumReport = 2;

double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// Moments of a sample. The state's accumulate relative to a fixed shift
// (the noise-free prediction) so that 10^6 terms lose no precision; the
// loss's sd is of the order of its mean, so its sums are taken directly.
struct Moments {
  EgoState sum = EgoState::Zero();
  StateMatrix outer = StateMatrix::Zero();
  double loss_sum = 0.0, loss_sq = 0.0;
  void Add(const Moments& o) {
    sum += o.sum;
    outer += o.outer;
    loss_sum += o.loss_sum;
    loss_sq += o.loss_sq;
  }
};

struct ReferenceStage {
  EgoState mean;
  StateMatrix covariance;
  double loss_mean = 0.0, loss_sd = 0.0;
};

// The stochastic model the propagators approximate, sampled directly and
// independently of the "montecarlo" plugin: x+ = F(x, u) + sqrt(Sigma^g(x,
// u)) eps with the learned mean and variance at each particle's own state
// (for the ego), xi+ = mean(xi) + sqrt(var(xi)) eps (for the obstacle
// transition). Particles come in blocks of 10^4 with one generator each, and
// the blocks are summed in order, so the result does not depend on the
// number of threads.
class Reference {
 public:
  // ego: propagate the ego through problem (loss against its first
  // obstacle forecast); otherwise the obstacle through the transition.
  Reference(const Instance& in, bool ego, int particles)
      : in_(in), ego_(ego), particles_(particles) {}

  bool Run(std::vector<ReferenceStage>* stages) {
    // Noise-free trajectory: the shift of the accumulators.
    EgoState x = ego_ ? in_.problem.x0 : in_.xi0;
    shifts_.clear();
    for (int k = 0; k < kHorizon; ++k) {
      if (!Step(k, x, nullptr, &x)) return false;
      for (int s = 0; s < kNumReport; ++s) {
        if (k + 1 == kReportStages[s]) shifts_.push_back(x);
      }
    }
    // Obstacle samples for the ego's loss: from the forecast's Gaussian,
    // as the propagators pair them (independent of the ego).
    if (ego_) {
      for (int s = 0; s < kNumReport; ++s) {
        Eigen::SelfAdjointEigenSolver<StateMatrix> eig(
            in_.problem.obstacles[0].covariances[kReportStages[s]]);
        factors_[s] = eig.eigenvectors() *
                      eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
      }
    }
    const int block = 10000;
    const int num_blocks = (particles_ + block - 1) / block;
    std::vector<std::vector<Moments>> sums(num_blocks,
                                           std::vector<Moments>(kNumReport));
    std::vector<char> ok(num_blocks, 1);
    const int num_threads = std::max(
        1, std::min(2, static_cast<int>(std::thread::hardware_concurrency())));
    std::vector<std::thread> threads;
    for (int t = 0; t < num_threads; ++t) {
      threads.emplace_back([&, t] {
        for (int b = t; b < num_blocks; b += num_threads) {
          const int begin = b * block;
          const int end = std::min(particles_, begin + block);
          ok[b] = RunBlock(b, end - begin, &sums[b]);
        }
      });
    }
    for (std::thread& th : threads) th.join();
    if (std::find(ok.begin(), ok.end(), 0) != ok.end()) return false;
    stages->assign(kNumReport, ReferenceStage());
    for (int s = 0; s < kNumReport; ++s) {
      Moments total;
      for (int b = 0; b < num_blocks; ++b) total.Add(sums[b][s]);
      const double n = particles_;
      const EgoState d = total.sum / n;
      ReferenceStage& r = (*stages)[s];
      r.mean = shifts_[s] + d;
      r.covariance = (total.outer - n * d * d.transpose()) / (n - 1.0);
      const double lm = total.loss_sum / n;
      r.loss_mean = lm;
      r.loss_sd =
          std::sqrt(std::max(0.0, (total.loss_sq - n * lm * lm) / (n - 1.0)));
    }
    return true;
  }

 private:
  // One step of one particle; eps null: noise-free.
  bool Step(int k, const EgoState& x, const double* eps, EgoState* next) const {
    double mean[4], var[4];
    if (ego_) {
      double xu[6] = {
          x[0], x[1], x[2], x[3], in_.controls(k, 0), in_.controls(k, 1)};
      double f[4];
      if (!in_.nominal.Evaluate(xu, f, nullptr) ||
          !in_.residual.Predict(xu, mean, var, nullptr, nullptr)) {
        return false;
      }
      for (int i = 0; i < 4; ++i) mean[i] += f[i];
    } else if (!in_.transition.Predict(x.data(), mean, var, nullptr, nullptr)) {
      return false;
    }
    for (int i = 0; i < 4; ++i) {
      (*next)[i] = mean[i];
      if (eps) (*next)[i] += std::sqrt(std::max(0.0, var[i])) * eps[i];
    }
    return next->allFinite();
  }

  bool RunBlock(int b, int n, std::vector<Moments>* sums) const {
    std::mt19937_64 rng(0x5eed0000ull + static_cast<uint64_t>(b));
    std::normal_distribution<double> normal(0.0, 1.0);
    for (int p = 0; p < n; ++p) {
      EgoState x = ego_ ? in_.problem.x0 : in_.xi0;
      int s = 0;
      for (int k = 0; k < kHorizon; ++k) {
        double eps[4];
        for (double& e : eps) e = normal(rng);
        if (!Step(k, x, eps, &x)) return false;
        if (s < kNumReport && k + 1 == kReportStages[s]) {
          Moments& m = (*sums)[s];
          const EgoState d = x - shifts_[s];
          m.sum += d;
          m.outer += d * d.transpose();
          if (ego_) {
            Eigen::Vector4d eta;
            for (int i = 0; i < 4; ++i) eta[i] = normal(rng);
            const ObstacleState xi =
                in_.problem.obstacles[0].means[kReportStages[s]] +
                factors_[s] * eta;
            double z[8], l;
            for (int i = 0; i < 4; ++i) {
              z[i] = x[i];
              z[4 + i] = xi[i];
            }
            if (!in_.loss.Evaluate(z, &l, nullptr)) return false;
            m.loss_sum += l;
            m.loss_sq += l * l;
          }
          ++s;
        }
      }
    }
    return true;
  }

  const Instance& in_;
  bool ego_;
  int particles_;
  std::vector<EgoState> shifts_;
  StateMatrix factors_[kNumReport];
};

// Errors of one prediction against the reference at one stage.
struct Errors {
  double mean = 0, cov = 0, loss_mean = 0, loss_sd = 0;
  // Mean square accumulation (RMS over seeds).
  void Add(const EgoState& mean_pred, const StateMatrix& cov_pred,
           const ReferenceStage& ref) {
    mean += (mean_pred.head<2>() - ref.mean.head<2>()).squaredNorm();
    cov +=
        std::pow((cov_pred - ref.covariance).norm() / ref.covariance.norm(), 2);
  }
};

void PrintReference(const char* what, const std::vector<ReferenceStage>& ref,
                    int particles, double seconds, bool with_loss) {
  std::printf("reference (%s): %d particles, %.0f s CPU\n", what, particles,
              seconds);
  for (int s = 0; s < kNumReport; ++s) {
    const ReferenceStage& r = ref[s];
    std::printf(
        "  k = %d: mean [%.4f %.4f %.4f %.4f], sd [%.4f %.4f %.4f %.4f]",
        kReportStages[s], r.mean[0], r.mean[1], r.mean[2], r.mean[3],
        std::sqrt(r.covariance(0, 0)), std::sqrt(r.covariance(1, 1)),
        std::sqrt(r.covariance(2, 2)), std::sqrt(r.covariance(3, 3)));
    if (with_loss) {
      std::printf(", loss mean %.4f sd %.4f", r.loss_mean, r.loss_sd);
    }
    std::printf("\n");
  }
}

void PrintFit(const char* what, const GaussianProcess& gp) {
  std::printf("%s GP: M = %d; per output (standardised) sf2 / sn2:", what,
              gp.NumPoints());
  for (const GpHyperparameters& h : gp.hyperparameters()) {
    std::printf(" %.3g / %.3g", h.signal_variance, h.noise_variance);
  }
  std::printf("\n");
}

struct Row {
  std::string label, name;
  PropagatorOptions options;
  int seeds;
};

std::vector<Row> Rows() {
  std::vector<Row> rows;
  PropagatorOptions o;
  rows.push_back({"ut (scaled, alpha 1)", "ut", o, 1});
  o.ut_alpha = 1e-2;
  rows.push_back({"ut (scaled, alpha 1e-2, paper code)", "ut", o, 1});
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
  return rows;
}

// Adds the best of five thread CPU times of fn() to *us [microseconds];
// false as soon as fn fails.
template <typename Fn>
bool BestOfFive(const Fn& fn, double* us) {
  double best = 1e30;
  for (int rep = 0; rep < 5; ++rep) {
    const double a = ThreadCpuSeconds();
    if (!fn()) return false;
    best = std::min(best, ThreadCpuSeconds() - a);
  }
  *us += best * 1e6;
  return true;
}

// Runs fn(propagator, &error) once per seed of the row, each with its own
// propagator (Monte Carlo seeds 1, 2, ...); reports the first failure.
template <typename Fn>
bool ForEachSeed(const Row& row, const Fn& fn) {
  for (int s = 0; s < row.seeds; ++s) {
    PropagatorOptions opt = row.options;
    opt.mc_seed = 1 + s;
    std::string error;
    auto prop = CreatePropagator(row.name, opt, &error);
    if (!prop || !fn(*prop, &error)) {
      std::fprintf(stderr, "%s failed: %s\n", row.label.c_str(), error.c_str());
      return false;
    }
  }
  return true;
}

// Errors at k = 10 and k = K of every plugin against the long Monte Carlo,
// ego and obstacle forecast, with the CPU time of one horizon with
// sensitivities (one forecast): the tables in docs/propagation.md.
int AccuracyTable(int reference_particles) {
  const Instance& in = GetInstance();
  PrintFit("ego residual", in.residual.gp());
  PrintFit("obstacle transition", in.transition.gp());

  std::vector<ReferenceStage> ego_ref, obs_ref;
  // The reference runs on worker threads: process CPU time, not this
  // thread's.
  const double p0 = static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
  if (!Reference(in, true, reference_particles).Run(&ego_ref)) {
    std::fprintf(stderr, "ego reference failed\n");
    return 1;
  }
  const double p1 = static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
  if (!Reference(in, false, reference_particles).Run(&obs_ref)) {
    std::fprintf(stderr, "obstacle reference failed\n");
    return 1;
  }
  const double p2 = static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
  PrintReference("ego", ego_ref, reference_particles, p1 - p0, true);
  PrintReference("obstacle", obs_ref, reference_particles, p2 - p1, false);
  std::printf("\n");

  std::printf(
      "ego, loss against the ut forecast of the obstacle:\n"
      "| plugin | mean err. k=10 (m) | cov err. k=10 | mean err. k=30 (m) | "
      "cov err. k=30 | loss mean err. k=30 | loss sd err. k=30 | CPU time "
      "with sens. (us) |\n|---|---|---|---|---|---|---|---|\n");
  for (const Row& row : Rows()) {
    Errors e[kNumReport];
    double us = 0;
    const bool ok = ForEachSeed(row, [&](const Propagator& prop,
                                         std::string* error) {
      Propagation out;
      if (!prop.Propagate(in.problem, in.controls, false, &out, error)) {
        return false;
      }
      for (int r = 0; r < kNumReport; ++r) {
        const StagePrediction& st = out.stages[kReportStages[r]];
        e[r].Add(st.mean, st.covariance, ego_ref[r]);
        e[r].loss_mean +=
            std::pow(st.losses[0].Mean() - ego_ref[r].loss_mean, 2);
        e[r].loss_sd +=
            std::pow(std::sqrt(std::max(0.0, st.losses[0].Variance())) -
                         ego_ref[r].loss_sd,
                     2);
      }
      return BestOfFive(
          [&] {
            return prop.Propagate(in.problem, in.controls, true, &out, error);
          },
          &us);
    });
    if (!ok) return 1;
    const double n = row.seeds;
    const Errors& a = e[0];
    const Errors& b = e[kNumReport - 1];
    std::printf("| %s | %.1e | %.1e | %.1e | %.1e | %.1e | %.1e | %.0f |\n",
                row.label.c_str(), std::sqrt(a.mean / n), std::sqrt(a.cov / n),
                std::sqrt(b.mean / n), std::sqrt(b.cov / n),
                std::sqrt(b.loss_mean / n), std::sqrt(b.loss_sd / n), us / n);
  }

  std::printf(
      "\nobstacle forecast through the transition GP:\n"
      "| plugin | mean err. k=10 (m) | cov err. k=10 | mean err. k=30 (m) | "
      "cov err. k=30 | CPU time (us) |\n|---|---|---|---|---|---|\n");
  for (const Row& row : Rows()) {
    Errors e[kNumReport];
    double us = 0;
    const bool ok =
        ForEachSeed(row, [&](const Propagator& prop, std::string* error) {
          ObstacleForecast fc;
          if (!BestOfFive(
                  [&] {
                    return prop.ForecastObstacle(in.transition, in.xi0,
                                                 kHorizon, &fc, error);
                  },
                  &us)) {
            return false;
          }
          for (int r = 0; r < kNumReport; ++r) {
            e[r].Add(fc.means[kReportStages[r]],
                     fc.covariances[kReportStages[r]], obs_ref[r]);
          }
          return true;
        });
    if (!ok) return 1;
    const double n = row.seeds;
    const Errors& a = e[0];
    const Errors& b = e[kNumReport - 1];
    std::printf("| %s | %.1e | %.1e | %.1e | %.1e | %.0f |\n",
                row.label.c_str(), std::sqrt(a.mean / n), std::sqrt(a.cov / n),
                std::sqrt(b.mean / n), std::sqrt(b.cov / n), us / n);
  }
  return 0;
}

}  // namespace
}  // namespace riskmpc

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--accuracy_table") == 0) {
      int particles = 1000000;
      if (i + 1 < argc) particles = std::atoi(argv[i + 1]);
      return riskmpc::AccuracyTable(particles > 1 ? particles : 1000000);
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
