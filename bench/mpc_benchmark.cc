// Cost of the MPC: one warm-started solve per propagation x risk x solver
// combination on a fixed instance (ego residual GP trained on M transitions
// of the true plant, one obstacle forecast by its GP), for horizons K and
// window sizes M; and the full control step (window update, obstacle
// forecast, solve) of the paper's presets in the closed loop of
// intersection_left_turn.
//
//   mpc_benchmark --benchmark_filter=Solve/ut/dr_cvar_bound
//   mpc_benchmark --benchmark_filter=ControlStep --benchmark_format=json
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "riskmpc/core/closed_loop.h"
#include "riskmpc/core/kinematic_bicycle.h"
#include "riskmpc/core/reference_path.h"
#include "riskmpc/core/safety_loss.h"
#include "riskmpc/core/vehicle_plant.h"
#include "riskmpc/learning/gp_dataset.h"
#include "riskmpc/learning/gp_residual_model.h"
#include "riskmpc/learning/gp_transition_model.h"
#include "riskmpc/solvers/methods.h"
#include "riskmpc/solvers/mpc_controller.h"
#include "riskmpc/solvers/mpc_problem.h"

namespace riskmpc {
namespace {

[[noreturn]] void Die(const std::string& what) {
  std::fprintf(stderr, "mpc_benchmark: %s\n", what.c_str());
  std::abort();
}

// The middle value (of an even count, the upper of the two); 0 for none.
double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// The solvers' split of their time (SolverSummary), summed over solves in
// milliseconds: the evaluations and the linear algebra. The latter is
// unreported (-1) once a solve that ran did not report it; a stage that
// fell back before solving has neither.
struct TimeSplit {
  double evaluation_ms = 0.0;
  double linear_solver_ms = 0.0;
  bool linear_solver_reported = true;

  void Add(double evaluation_s, double linear_solver_s, bool solved) {
    evaluation_ms += 1e3 * evaluation_s;
    if (linear_solver_s >= 0.0) {
      linear_solver_ms += 1e3 * linear_solver_s;
    } else if (solved) {
      linear_solver_reported = false;
    }
  }
  // Means over `count` solves or steps, as the counters evaluation_ms and
  // linear_solver_ms.
  void Report(double count, benchmark::State* state) const {
    state->counters["evaluation_ms"] = count > 0 ? evaluation_ms / count : 0.0;
    state->counters["linear_solver_ms"] =
        count > 0 && linear_solver_reported ? linear_solver_ms / count : -1.0;
  }
};

// Where the instance's car drives: at 3.3 m/s, slower than the ego, which
// then closes in on it within a K = 60 horizon (6 s) but not within K = 30;
// or at 6.5 m/s, pulling away, so that no horizon comes near it.
constexpr double kSlowCar = 3.3;
constexpr double kPullingAwayCar = 6.5;

// A fixed MPC instance: the ego at 5 m/s on a straight lane, a car 12 m
// ahead and 1.5 m to the left at car_speed; both GPs trained on M
// transitions.
struct Instance {
  KinematicBicycleModel nominal;
  std::unique_ptr<GpResidualModel> residual;
  std::unique_ptr<GpTransitionModel> transition;
  SafetyLoss loss{5.04};
  MpcStage stage;
  double car_speed;

  Instance(int horizon, int window, double speed = kSlowCar)
      : car_speed(speed) {
    // Ego data: the true plant driven by a gentle weave.
    VehiclePlant plant;
    plant.Reset(EgoState(0, 0, 0, 5.0));
    std::vector<EgoState> xs{plant.Observe()};
    std::vector<Input> us;
    for (int t = 0; t < window; ++t) {
      const Input u(0.3 * std::sin(0.1 * t), 0.03 * std::sin(0.07 * t));
      plant.Step(u, 0.1);
      us.push_back(u);
      xs.push_back(plant.Observe());
    }
    std::string error;
    GpDataset ego;
    if (!BuildResidualDataset(xs, us, nominal, window, &ego, &error))
      Die(error);
    GpResidualModel::Options ro;
    ro.gp.window_size = window;
    residual = std::make_unique<GpResidualModel>(ro);
    GpFitReport report;
    if (!residual->Fit(ego, true, &report)) Die(report.message);
    // Obstacle data: the car at car_speed with a little speed wobble.
    std::vector<ObstacleState> obs;
    double y = 0.0;
    for (int t = 0; t <= window; ++t) {
      const double v = car_speed + 0.2 * std::sin(0.2 * t);
      obs.push_back(ObstacleState(12.0 + y, 1.5, 0.0, v));
      y += 0.1 * v;
    }
    GpDataset env;
    if (!BuildObstacleDataset(obs, ObstacleTarget::kIncrement, window, &env,
                              &error)) {
      Die(error);
    }
    GpTransitionModel::Options to;
    to.gp.window_size = window;
    transition = std::make_unique<GpTransitionModel>(to);
    if (!transition->Fit(env, true, &report)) Die(report.message);

    stage = Build(horizon, EgoState(0, 0, 0, 5.0),
                  ObstacleState(12.0, 1.5, 0.0, car_speed), 0, Input::Zero());
  }

  // The stage one control period later, as the closed loop would pose it:
  // the ego moved by the true plant under u, the obstacle 0.1 s further on
  // its path, the reference one stage on.
  MpcStage Next(const Input& u) const {
    VehiclePlant plant;
    plant.Reset(stage.propagation.x0);
    plant.Step(u, 0.1);
    return Build(stage.propagation.horizon, plant.Observe(),
                 ObstacleState(12.0 + 0.1 * car_speed, 1.5, 0.0,
                               car_speed + 0.2 * std::sin(0.2)),
                 1, u);
  }

 private:
  MpcStage Build(int horizon, const EgoState& x0, const ObstacleState& obstacle,
                 int offset, const Input& previous) const {
    std::string error;
    auto ut = CreatePropagator("ut", PropagatorOptions(), &error);
    ObstacleForecast forecast;
    if (!ut->ForecastObstacle(*transition, obstacle, horizon, &forecast,
                              &error)) {
      Die(error);
    }
    MpcStage s;
    s.propagation.nominal = &nominal;
    s.propagation.residual = residual.get();
    s.propagation.loss = &loss;
    s.propagation.x0 = x0;
    s.propagation.horizon = horizon;
    s.propagation.obstacles.push_back(forecast);
    for (int k = 0; k <= horizon; ++k) {
      s.reference.push_back(EgoState(0.5 * (k + offset), 0, 0, 5.0));
      s.lane_centres.push_back(Eigen::Vector2d(0.5 * (k + offset), 0));
      s.lane_normals.push_back(Eigen::Vector2d(0, 1));
    }
    s.previous_input = previous;
    s.right_limit = -2.325;
    s.left_limit = 4.325;
    return s;
  }
};

// One warm-started solve, as in the closed loop: the instance is solved
// to convergence once outside the timed loop (a budget of 500 iterations);
// its first control moves the ego (true plant) and the obstacle one period
// on, and each timed solve, with the closed loop's budget, solves that next
// stage from the plan shifted by one stage and its multipliers. (Solving
// the same instance again from its own shifted plan, as this benchmark did
// before, starts from a perturbed optimum of an unchanged problem, and at
// K = 60 and M = 100, 200 used the whole budget.)
void BM_Solve(benchmark::State& state, std::string propagation,
              std::string risk, std::string solver_name, CeresSettings ceres,
              std::string sqp_qp_solver, double car_speed) {
  const int horizon = static_cast<int>(state.range(0));
  const int window = static_cast<int>(state.range(1));
  Instance instance(horizon, window, car_speed);
  std::string error;
  auto propagator = CreatePropagator(propagation, PropagatorOptions(), &error);
  auto measure = CreateRiskMeasure(risk, RiskOptions(), &error);
  NlpSolverOptions so = MpcController::Options::DefaultSolverOptions();
  ceres.ApplyTo(&so);
  so.sqp_qp_solver = sqp_qp_solver;
  auto solver = CreateNlpSolver(solver_name, so, &error);
  if (!propagator || !measure || !solver) Die(error);
  MpcProblemOptions po;
  po.horizon = horizon;
  MpcProblem problem(*propagator, *measure, po);
  if (!problem.SetStage(instance.stage, &error)) Die(error);
  NlpSolverOptions converge = so;
  converge.max_iterations = 500;
  converge.max_time_seconds = 60.0;
  auto reference = CreateNlpSolver(solver_name, converge, &error);
  if (!reference) Die(error);
  Eigen::VectorXd solved = Eigen::VectorXd::Zero(problem.NumVariables());
  SolverWarmStart warm;
  const SolverSummary first = reference->Solve(problem, solved.data(), &warm);
  if (!problem.SetStage(instance.Next(solved.head<2>()), &error)) Die(error);
  Eigen::VectorXd start = solved;
  start.head(start.size() - 2) = solved.tail(solved.size() - 2);
  int iterations = 0, evaluations = 0;
  double violation = 0.0;
  TimeSplit split;  // where the solves' time went
  for (auto _ : state) {
    Eigen::VectorXd z = start;
    SolverWarmStart w = warm;
    const int before = problem.num_propagations();
    const SolverSummary s = solver->Solve(problem, z.data(), &w);
    evaluations += problem.num_propagations() - before;
    iterations += s.iterations;
    violation = std::max(violation, s.max_violation);
    split.Add(s.evaluation_time_seconds, s.linear_solver_time_seconds, true);
    benchmark::DoNotOptimize(z.data());
  }
  state.counters["iterations"] =
      benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
  state.counters["evaluations"] =
      benchmark::Counter(evaluations, benchmark::Counter::kAvgIterations);
  state.counters["max_violation"] = violation;
  split.Report(static_cast<double>(state.iterations()), &state);
  // The reference solve: its iterations and whether it converged.
  state.counters["reference_iterations"] = first.iterations;
  state.counters["reference_converged"] =
      first.termination == SolverTermination::kConverged ? 1.0 : 0.0;
  // How far from feasible it ended (0: feasible), and why it stopped.
  state.counters["reference_violation"] = first.max_violation;
  state.SetLabel("reference: " + first.message);
}

// One propagation of the horizon with sensitivities on the same instance.
void BM_Propagate(benchmark::State& state, std::string propagation) {
  const int horizon = static_cast<int>(state.range(0));
  const int window = static_cast<int>(state.range(1));
  Instance instance(horizon, window);
  std::string error;
  auto propagator = CreatePropagator(propagation, PropagatorOptions(), &error);
  if (!propagator) Die(error);
  Eigen::MatrixX2d u = Eigen::MatrixX2d::Zero(horizon, 2);
  Propagation out;
  for (auto _ : state) {
    if (!propagator->Propagate(instance.stage.propagation, u, true, &out,
                               &error)) {
      Die(error);
    }
    benchmark::DoNotOptimize(out.stages.data());
  }
}

// The full control step of a preset in the closed loop: observation in,
// control out (window update, obstacle forecast, solve). Each benchmark
// iteration replays the same segment of one run: 60 untimed steps (the
// window fills at 50), then kTimedSteps steps through the intersection, each
// timed alone. The counters give the median, p95 and mean per step over all
// timed steps, the fallback stages, and the model evaluations per step; the
// targets are medians. ceres: how ceres_al configures Ceres, sqp_qp_solver
// sqp's QP solver, and shift_multipliers whether the controller shifts the
// warm start's multipliers by one stage (the presets' by default; the others
// for a study).
constexpr int kTimedSteps = 150;

void BM_ControlStep(benchmark::State& state, std::string method,
                    MethodSettings settings) {
  std::string error;
  auto scenario = LoadScenario("intersection_left_turn", &error);
  if (!scenario) Die(error);
  MethodSpec spec;
  if (!ParseMethod(method, &spec, &error)) Die(error);
  spec.settings = settings;
  const int warmup = 60;
  std::vector<double> step_ms;
  int fallbacks = 0;
  long evaluations = 0, jacobian_evaluations = 0;
  // The controller's own phases, summed over the timed steps.
  double learn_ms = 0.0, forecast_ms = 0.0, solver_ms = 0.0;
  TimeSplit split;  // within the solver
  for (auto _ : state) {
    state.PauseTiming();
    std::unique_ptr<Controller> controller = CreateController(spec, &error);
    if (!controller || !controller->Reset(*scenario, &error)) Die(error);
    Simulator sim(*scenario, 3);
    std::vector<Observation> history;
    for (int t = 0; t < warmup; ++t) {
      history.push_back(sim.Observe());
      StageReport report;
      sim.Step(controller->Compute(history, &report));
    }
    state.ResumeTiming();
    for (int t = 0; t < kTimedSteps; ++t) {
      history.push_back(sim.Observe());
      StageReport report;
      const auto start = std::chrono::steady_clock::now();
      const Input u = controller->Compute(history, &report);
      step_ms.push_back(std::chrono::duration<double, std::milli>(
                            std::chrono::steady_clock::now() - start)
                            .count());
      state.PauseTiming();
      fallbacks += report.fallback ? 1 : 0;
      evaluations += report.evaluations;
      jacobian_evaluations += report.jacobian_evaluations;
      learn_ms += 1e3 * report.learn_time_s;
      forecast_ms += 1e3 * report.forecast_time_s;
      solver_ms += 1e3 * report.solver_time_s;
      split.Add(report.evaluation_time_s, report.linear_solver_time_s,
                report.solver_time_s > 0.0);
      sim.Step(u);
      state.ResumeTiming();
    }
  }
  std::sort(step_ms.begin(), step_ms.end());
  const size_t n = step_ms.size();
  double sum = 0.0;
  for (double t : step_ms) sum += t;
  state.counters["median_ms"] = n > 0 ? step_ms[n / 2] : 0.0;
  state.counters["p95_ms"] =
      n > 0 ? step_ms[std::min(n - 1, static_cast<size_t>(0.95 * n))] : 0.0;
  state.counters["mean_ms"] = n > 0 ? sum / n : 0.0;
  state.counters["fallback_stages"] =
      n > 0 ? static_cast<double>(fallbacks) / state.iterations() : 0.0;
  // Model evaluations of the solves per timed step, and those of them with
  // sensitivities (the costly ones).
  state.counters["evaluations"] =
      n > 0 ? static_cast<double>(evaluations) / n : 0.0;
  state.counters["jacobian_evaluations"] =
      n > 0 ? static_cast<double>(jacobian_evaluations) / n : 0.0;
  // Mean milliseconds per timed step in the window update with its refits,
  // the obstacle forecast and the solver (means add up; medians do not).
  state.counters["learn_ms"] = n > 0 ? learn_ms / n : 0.0;
  state.counters["forecast_ms"] = n > 0 ? forecast_ms / n : 0.0;
  state.counters["solver_ms"] = n > 0 ? solver_ms / n : 0.0;
  split.Report(static_cast<double>(n), &state);
}

// One step of a timed closed loop: its wall time in Compute, its learning
// time, and whether it planned with the learned models.
struct TimedStep {
  double ms = 0.0;
  double learn_ms = 0.0;
  bool learning = false;
};

// The first `steps` steps of seed 3 of the scenario, as BM_ControlStep, each
// timed; before_step(t), when given, runs before step t (a pace).
std::vector<TimedStep> TimeSteps(
    const Scenario& scenario, const MethodSpec& spec, int steps,
    const std::function<void(int)>& before_step = nullptr) {
  std::string error;
  std::unique_ptr<Controller> controller = CreateController(spec, &error);
  if (!controller || !controller->Reset(scenario, &error)) Die(error);
  Simulator sim(scenario, 3);
  std::vector<Observation> history;
  std::vector<TimedStep> timed(steps);
  for (int t = 0; t < steps; ++t) {
    if (before_step) before_step(t);
    history.push_back(sim.Observe());
    StageReport report;
    const auto start = std::chrono::steady_clock::now();
    const Input u = controller->Compute(history, &report);
    timed[t].ms = std::chrono::duration<double, std::milli>(
                      std::chrono::steady_clock::now() - start)
                      .count();
    timed[t].learn_ms = 1e3 * report.learn_time_s;
    timed[t].learning = report.learning;
    sim.Step(u);
  }
  return timed;
}

// The step at which the windows fill and the GP hyperparameters are fitted
// (the slowest of every learned run, docs/performance.md), with the fits on
// `threads` threads (MethodSpec::learning_threads; the same closed loop for
// any value). Seed 3, as BM_ControlStep; counters: that step's time and its
// learning time, medians over the benchmark's iterations.
void BM_WindowFillStep(benchmark::State& state, std::string method,
                       int threads) {
  std::string error;
  auto scenario = LoadScenario("intersection_left_turn", &error);
  if (!scenario) Die(error);
  MethodSpec spec;
  if (!ParseMethod(method, &spec, &error)) Die(error);
  spec.learning_threads = threads;
  std::vector<double> fill_ms, learn_ms;
  for (auto _ : state) {
    const std::vector<TimedStep> steps = TimeSteps(*scenario, spec, 56);
    // The first step with the most learning time (the fit).
    const TimedStep* fill = &steps[0];
    for (const TimedStep& s : steps) {
      if (s.learn_ms > fill->learn_ms) fill = &s;
    }
    fill_ms.push_back(fill->ms);
    learn_ms.push_back(fill->learn_ms);
  }
  state.counters["fill_step_ms"] = Median(fill_ms);
  state.counters["fill_learn_ms"] = Median(learn_ms);
}

// The steps around the windows' filling at the scenario's real-time pace,
// with the hyperparameter fit in the background and taken up `fit_delay`
// stages on (MethodSettings::fit_delay; other iterates than the presets',
// whose fit runs within its stage): steps 0 to 44 run back to back, then
// each step starts one control period (ts) after the one before, as on the
// car, so that the fit has the periods to itself on the other core. Seed 3;
// counters (medians over the benchmark's iterations): the step that starts
// the fit, the step that takes it up (with any wait for it), and the
// slowest of the paced steps 45 to 64.
void BM_PacedWindowFill(benchmark::State& state, std::string method,
                        int fit_delay) {
  std::string error;
  auto scenario = LoadScenario("intersection_left_turn", &error);
  if (!scenario) Die(error);
  MethodSpec spec;
  if (!ParseMethod(method, &spec, &error)) Die(error);
  spec.settings.fit_delay = fit_delay;
  constexpr int kFirstPaced = 45, kSteps = 65;
  const auto period = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::duration<double>(scenario->ts));
  std::vector<double> start_ms, take_up_ms, worst_ms;
  for (auto _ : state) {
    std::chrono::steady_clock::time_point next;
    auto pace = [&](int t) {
      if (t == kFirstPaced - 1) next = std::chrono::steady_clock::now();
      if (t < kFirstPaced) return;
      next += period;
      std::this_thread::sleep_until(next);
    };
    const std::vector<TimedStep> steps =
        TimeSteps(*scenario, spec, kSteps, pace);
    int first_learning = -1;
    for (int t = 0; t < kSteps && first_learning < 0; ++t) {
      if (steps[t].learning) first_learning = t;
    }
    // (No learning step at all gives a start below 0.)
    const int fit_start = first_learning - fit_delay;
    if (fit_start < kFirstPaced) {
      Die("the fit taken up at step " + std::to_string(first_learning) +
          " started before the paced steps");
    }
    start_ms.push_back(steps[fit_start].ms);
    take_up_ms.push_back(steps[first_learning].ms);
    double worst = 0.0;
    for (int t = kFirstPaced; t < kSteps; ++t) {
      worst = std::max(worst, steps[t].ms);
    }
    worst_ms.push_back(worst);
  }
  state.counters["fit_start_step_ms"] = Median(start_ms);
  state.counters["take_up_step_ms"] = Median(take_up_ms);
  state.counters["worst_paced_step_ms"] = Median(worst_ms);
}

// The reference path's projection as a control step asks for it: the
// corridor at each stage of a K = 30 horizon along the intersection's
// 2600-segment path (the MPC controller projects K + 1 points per step).
void BM_ReferenceProjection(benchmark::State& state) {
  std::string error;
  auto scenario = LoadScenario("intersection_left_turn", &error);
  if (!scenario) Die(error);
  const ReferencePath reference(*scenario);
  const Polyline& path = reference.path();
  const Point2 start = scenario->ego.start.head<2>();
  double sum = 0.0;
  for (auto _ : state) {
    for (int k = 0; k <= 30; ++k) {
      // 0.15 m beside the path, one waypoint per stage from y = 60 m on.
      sum += path.Project(start + Point2(0.15, 60.0 + 0.5 * k)).s;
    }
    benchmark::DoNotOptimize(sum);
  }
  state.counters["segments"] = static_cast<double>(path.points().size() - 1);
}
BENCHMARK(BM_ReferenceProjection)->Unit(benchmark::kMicrosecond);

// The presets' Ceres settings with one of them changed, for a study.
CeresSettings WithCeres(std::string CeresSettings::*field,
                        const std::string& value) {
  CeresSettings ceres;
  ceres.*field = value;
  return ceres;
}

void RegisterAll() {
  // sqp's QP solver: the presets', and for studies the interior-point QP
  // alone and the dual active set without its warm start.
  const std::string preset_qp = NlpSolverOptions().sqp_qp_solver;
  // The two studies, each a benchmark name suffix and its QP solver.
  const std::pair<std::string, std::string> qp_studies[] = {
      {"interior_point_qp", "interior_point"},
      {"cold_qp", "dual_active_set_cold"}};
  const std::vector<std::vector<int64_t>> sizes = {
      {10, 50}, {30, 25}, {30, 50}, {30, 100}, {30, 200}, {60, 50}};
  for (const std::string& p : PropagatorNames()) {
    auto* b = benchmark::RegisterBenchmark(("BM_Propagate/" + p).c_str(),
                                           BM_Propagate, p);
    b->ArgNames({"K", "M"})->Unit(benchmark::kMicrosecond);
    for (const auto& s : sizes) b->Args(s);
  }
  for (const std::string& p : PropagatorNames()) {
    for (const std::string& r : RiskMeasureNames()) {
      for (const std::string& s : NlpSolverNames()) {
        auto* b = benchmark::RegisterBenchmark(
            ("BM_Solve/" + p + "/" + r + "/" + s).c_str(), BM_Solve, p, r, s,
            CeresSettings(), preset_qp, kSlowCar);
        b->ArgNames({"K", "M"})->Unit(benchmark::kMicrosecond);
        // The full size grid for the paper's propagator, K = 30, M = 50 for
        // the other combinations.
        if (p == "ut" && (r == "dr_cvar_bound" || r == "mean")) {
          for (const auto& sz : sizes) b->Args(sz);
        } else {
          b->Args({30, 50});
        }
      }
    }
  }
  // A study: the growth of the DR-UT-MPC solve with the trust-region step
  // from the normal equations (other iterates than the presets').
  const CeresSettings normal_equations =
      WithCeres(&CeresSettings::linear_solver, "dense_normal_cholesky");
  auto* cholesky = benchmark::RegisterBenchmark(
      "BM_Solve/ut/dr_cvar_bound/ceres_al/dense_normal_cholesky", BM_Solve,
      "ut", "dr_cvar_bound", "ceres_al", normal_equations, preset_qp, kSlowCar);
  cholesky->ArgNames({"K", "M"})->Unit(benchmark::kMicrosecond);
  for (const auto& sz : {std::vector<int64_t>{30, 50}, {60, 50}, {30, 200}}) {
    cholesky->Args(sz);
  }
  // A study: the growth with K on an instance whose car pulls away, so
  // that the risk constraints stay inactive at K = 60 as at K = 30 (on the
  // instance above, the K = 60 horizon closes in on the car).
  for (const char* s : {"ceres_al", "sqp"}) {
    auto* away = benchmark::RegisterBenchmark(
        ("BM_Solve/ut/dr_cvar_bound/" + std::string(s) + "/pulling_away_car")
            .c_str(),
        BM_Solve, "ut", "dr_cvar_bound", s, CeresSettings(), preset_qp,
        kPullingAwayCar);
    away->ArgNames({"K", "M"})->Unit(benchmark::kMicrosecond);
    for (const auto& sz : {std::vector<int64_t>{30, 50}, {60, 50}}) {
      away->Args(sz);
    }
  }
  // Studies: sqp with the interior-point QP alone, the QP of the versions
  // before the dual active set (other iterates), and with the dual active
  // set started cold at every QP (the same iterates up to round-off).
  for (const auto& [suffix, qp_solver] : qp_studies) {
    auto* study = benchmark::RegisterBenchmark(
        ("BM_Solve/ut/dr_cvar_bound/sqp/" + suffix).c_str(), BM_Solve, "ut",
        "dr_cvar_bound", "sqp", CeresSettings(), qp_solver, kSlowCar);
    study->ArgNames({"K", "M"})->Unit(benchmark::kMicrosecond);
    for (const auto& sz : {std::vector<int64_t>{30, 50}, {60, 50}}) {
      study->Args(sz);
    }
  }
  std::vector<std::string> steps = {"vanilla-mpc", "mean-mpc", "cvar-mpc",
                                    "dr-ut-mpc"};
  for (const std::string& s : NlpSolverNames()) {
    if (s != "ceres_al") steps.push_back("dr-ut-mpc@" + s);
  }
  // The real-time iteration: two SQP steps per control step.
  steps.push_back("dr-ut-mpc@sqp:2");
  // Vanilla-MPC with the same two, for DR-UT / Vanilla with sqp.
  steps.push_back("vanilla-mpc@sqp");
  steps.push_back("vanilla-mpc@sqp:2");
  // A study (other iterates): ceres_al with smaller budgets per stage than
  // the presets' 20, for both methods (docs/results.md, "Iteration
  // budgets").
  for (const std::string budget : {"10", "5"}) {
    steps.push_back("dr-ut-mpc@ceres_al:" + budget);
    steps.push_back("vanilla-mpc@ceres_al:" + budget);
  }
  for (const std::string& m : steps) {
    benchmark::RegisterBenchmark(("BM_ControlStep/" + m).c_str(),
                                 BM_ControlStep, m, MethodSettings())
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1);
  }
  for (const std::string m : {"dr-ut-mpc@sqp", "dr-ut-mpc@sqp:2"}) {
    for (const auto& [suffix, qp_solver] : qp_studies) {
      MethodSettings settings;
      settings.sqp_qp_solver = qp_solver;
      benchmark::RegisterBenchmark(
          ("BM_ControlStep/" + m + "/" + suffix).c_str(), BM_ControlStep, m,
          settings)
          ->Unit(benchmark::kMillisecond)
          ->Iterations(1);
    }
  }
  // Studies, not the presets (other iterates): Ceres' line search
  // backtracking on values alone, so that a rejected candidate costs no
  // Jacobian; the dogleg trust region, which reuses its factorization after
  // a rejected step; the trust-region step from the normal equations.
  const std::pair<std::string, CeresSettings> studies[] = {
      {"quadratic_line_search",
       WithCeres(&CeresSettings::line_search_interpolation, "quadratic")},
      {"bisection_line_search",
       WithCeres(&CeresSettings::line_search_interpolation, "bisection")},
      {"dogleg_trust_region",
       WithCeres(&CeresSettings::trust_region, "dogleg")},
      {"dense_normal_cholesky", normal_equations}};
  for (const auto& [suffix, ceres] : studies) {
    MethodSettings settings;
    settings.ceres = ceres;
    for (const std::string m : {"vanilla-mpc", "dr-ut-mpc"}) {
      benchmark::RegisterBenchmark(
          ("BM_ControlStep/" + m + "/" + suffix).c_str(), BM_ControlStep, m,
          settings)
          ->Unit(benchmark::kMillisecond)
          ->Iterations(1);
    }
  }
  for (const int threads : {1, 2}) {
    benchmark::RegisterBenchmark(
        ("BM_WindowFillStep/dr-ut-mpc/threads:" + std::to_string(threads))
            .c_str(),
        BM_WindowFillStep, "dr-ut-mpc", threads)
        ->Unit(benchmark::kMillisecond)
        ->Iterations(3);
  }
  // The same fill with the fit in the background, at the real-time pace.
  benchmark::RegisterBenchmark("BM_WindowFillStep/dr-ut-mpc/paced/fit_delay:5",
                               BM_PacedWindowFill, "dr-ut-mpc", 5)
      ->Unit(benchmark::kMillisecond)
      ->Iterations(3);
  // A study (other iterates): the warm start's multipliers shifted by one
  // stage with the plan.
  MethodSettings shifted;
  shifted.shift_multipliers = true;
  for (const std::string m :
       {"vanilla-mpc", "dr-ut-mpc", "dr-ut-mpc@sqp", "dr-ut-mpc@sqp:2"}) {
    benchmark::RegisterBenchmark(
        ("BM_ControlStep/" + m + "/shifted_multipliers").c_str(),
        BM_ControlStep, m, shifted)
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1);
  }
}

}  // namespace
}  // namespace riskmpc

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  riskmpc::RegisterAll();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
