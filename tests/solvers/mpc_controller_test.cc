#include "riskmpc/solvers/mpc_controller.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "riskmpc/core/closed_loop.h"
#include "riskmpc/solvers/methods.h"

namespace riskmpc {
namespace {

Scenario Load(const std::string& name) {
  std::string error;
  auto s = LoadScenario(name, &error);
  EXPECT_TRUE(s) << error;
  return *s;
}

class PresetSmokeTest : public ::testing::TestWithParam<std::string> {};

// One seed, 100 steps: the window fills at step 50, so every learning preset
// runs both phases of Algorithm 1.
TEST_P(PresetSmokeTest, RunsAHundredStepsWithinTheLimitsAndWithoutCollision) {
  const Scenario s = Load("intersection_left_turn");
  MethodSpec spec;
  std::string error;
  ASSERT_TRUE(ParseMethod(GetParam(), &spec, &error)) << error;
  auto controller = CreateController(spec, &error);
  ASSERT_TRUE(controller) << error;
  RunOptions options;
  options.seed = 1;
  options.steps = 100;
  RunMetrics m;
  ASSERT_TRUE(RunClosedLoop(s, controller.get(), options, &m, &error)) << error;
  EXPECT_EQ(m.steps, 100);
  EXPECT_EQ(m.replaced_controls, 0);  // every output finite and in limits
  EXPECT_FALSE(m.collided);
  EXPECT_EQ(m.lane_violation_steps, 0);
  EXPECT_GT(m.progress, 30.0);
  if (spec.learning) {
    auto* mpc = dynamic_cast<MpcController*>(controller.get());
    ASSERT_NE(mpc, nullptr);
    EXPECT_TRUE(mpc->learning_active());
  }
}

INSTANTIATE_TEST_SUITE_P(PaperMethods, PresetSmokeTest,
                         ::testing::Values("vanilla-mpc", "mean-mpc",
                                           "cvar-mpc", "dr-ut-mpc"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& c : n) c = (c == '-') ? '_' : c;
                           return n;
                         });

// The obstacle sits on the ego: no control satisfies the constraint.
Scenario ImpossibleInstance() {
  Scenario s = Load("static_obstacle");
  s.agents[0].start_offset = RandomValue::Fixed(0.0);
  s.agents[0].route.start = Point2(1.75, 1.0);
  return s;
}

MpcController::Options VanillaOptions() {
  MpcController::Options o;
  o.name = "vanilla-mpc";
  o.risk = "mean";
  o.learning = false;
  return o;
}

// The first control step of a controller with options o on
// ImpossibleInstance().
void FirstStepOnTheImpossibleInstance(const MpcController::Options& o,
                                      StageReport* report, Input* u) {
  const Scenario s = ImpossibleInstance();
  MpcController controller(o);
  std::string error;
  ASSERT_TRUE(controller.Reset(s, &error)) << error;
  Simulator sim(s, 0);
  const std::vector<Observation> history{sim.Observe()};
  *u = controller.Compute(history, report);
}

TEST(MpcController, AppliesAndRecordsTheFallbackOnAnImpossibleInstance) {
  StageReport report;
  Input u;
  ASSERT_NO_FATAL_FAILURE(
      FirstStepOnTheImpossibleInstance(VanillaOptions(), &report, &u));
  EXPECT_TRUE(report.fallback);
  EXPECT_TRUE(report.infeasible);
  EXPECT_NE(report.message.find("fallback"), std::string::npos)
      << report.message;
  // No plan yet: the fallback brakes, within the limits.
  EXPECT_DOUBLE_EQ(u[kAccel], -3.0);
  EXPECT_TRUE(std::isfinite(u[kSteer]));
}

// On the same instance braking violates the constraint as much as any plan
// does (the overlap at the first stage cannot be undone), so with
// accept_if_no_worse_than_braking the solver's plan is applied instead, and
// the report says why.
TEST(MpcController, AppliesAPlanNoWorseThanBrakingWhenNoneIsFeasible) {
  MpcController::Options o = VanillaOptions();
  o.accept_if_no_worse_than_braking = true;
  StageReport report;
  Input u;
  ASSERT_NO_FATAL_FAILURE(FirstStepOnTheImpossibleInstance(o, &report, &u));
  EXPECT_FALSE(report.fallback) << report.message;
  EXPECT_TRUE(report.infeasible);
  EXPECT_GT(report.max_violation, 0.05);
  EXPECT_NE(report.message.find("no worse than braking"), std::string::npos)
      << report.message;
  EXPECT_TRUE(u.allFinite());
  EXPECT_LE(std::abs(u[kAccel]), 3.0);
}

// A car at rest outside its lane corridor (the limits are moved so that the
// lane centre violates the left one by 0.3 m): no plan meets the lane
// constraints at the first stages, and braking keeps the violation. Plans
// are held to the violation the car already has, so it drives off instead
// of braking for good; the metrics still count every step outside the lane.
TEST(MpcController, DrivesOffWhenOnlyTheLaneCorridorIsViolated) {
  Scenario s = Load("static_obstacle");
  s.ego.start[kV] = 0.0;
  s.road.left_limit = -0.3;
  s.road.right_limit = -1.0;
  MpcController controller(VanillaOptions());
  RunOptions options;
  options.seed = 0;
  options.steps = 30;
  RunMetrics m;
  std::string error;
  ASSERT_TRUE(RunClosedLoop(s, &controller, options, &m, &error)) << error;
  // Some plans still leave the corridor further than the car is now and
  // fall back; held to the corridor itself, all 30 stages did.
  EXPECT_LT(m.fallback_stages, 15);
  EXPECT_GT(m.progress, 3.0);
  EXPECT_GT(m.lane_violation_steps, 0);
  EXPECT_GT(m.max_violation, 0.05);  // the solves did violate the lane
}

TEST(MpcController, BrakesOnANonFiniteObservation) {
  const Scenario s = Load("static_obstacle");
  MethodSpec spec;
  std::string error;
  ASSERT_TRUE(ParseMethod("dr-ut-mpc", &spec, &error));
  auto controller = CreateController(spec, &error);
  ASSERT_TRUE(controller->Reset(s, &error)) << error;
  Simulator sim(s, 0);
  Observation obs = sim.Observe();
  obs.ego[kX] = NAN;
  StageReport report;
  const Input u = controller->Compute({obs}, &report);
  EXPECT_TRUE(report.fallback);
  EXPECT_TRUE(u.allFinite());
  EXPECT_NE(report.message.find("non-finite"), std::string::npos);
}

// The phases of a stage are timed inside its wall time: the window update
// (and the hyperparameter fit once the windows are full), the obstacle
// forecast and the solve; a learning-free controller spends none on
// learning, and a stage that falls back before solving still reports its
// own time.
TEST(MpcController, ReportsWhereTheStageTimeWent) {
  const Scenario s = Load("static_obstacle");
  for (const bool learning : {false, true}) {
    MpcController::Options o;
    o.learning = learning;
    o.window = 5;  // the windows fill, and the GPs are fitted, at stage 5
    o.problem.horizon = 10;
    MpcController controller(o);
    std::string error;
    ASSERT_TRUE(controller.Reset(s, &error)) << error;
    Simulator sim(s, 0);
    std::vector<Observation> history;
    double fit_stage_learn = 0.0, other_learn_max = 0.0;
    int iterating_stages = 0;  // stages whose solve took a step
    for (int step = 0; step < 8; ++step) {
      history.push_back(sim.Observe());
      StageReport r;
      const auto start = std::chrono::steady_clock::now();
      const Input u = controller.Compute(history, &r);
      const double outside = std::chrono::duration<double>(
                                 std::chrono::steady_clock::now() - start)
                                 .count();
      ASSERT_TRUE(u.allFinite());
      EXPECT_GT(r.solve_time_s, 0.0) << step;
      EXPECT_LE(r.solve_time_s, outside) << step;
      EXPECT_GT(r.solver_time_s, 0.0) << step;
      EXPECT_GT(r.forecast_time_s, 0.0) << step;
      EXPECT_GE(r.learn_time_s, 0.0) << step;
      EXPECT_LE(r.learn_time_s + r.forecast_time_s + r.solver_time_s,
                r.solve_time_s)
          << step;
      // Within the solve (ceres_al): the evaluations and Ceres' linear
      // solver, disjoint; a solve that stops at its start (iteration 0)
      // solves no linear system.
      EXPECT_GT(r.evaluation_time_s, 0.0) << step;
      if (r.iterations > 0) {
        ++iterating_stages;
        EXPECT_GT(r.linear_solver_time_s, 0.0) << step;
      } else {
        EXPECT_EQ(r.linear_solver_time_s, 0.0) << step;
      }
      EXPECT_LE(r.evaluation_time_s + r.linear_solver_time_s,
                r.solver_time_s + 1e-6)
          << step;
      if (!learning) {
        EXPECT_EQ(r.learn_time_s, 0.0) << step;
      } else if (step == 5) {
        EXPECT_TRUE(r.learning) << r.message;
        fit_stage_learn = r.learn_time_s;
      } else if (step >= 1) {
        EXPECT_GT(r.learn_time_s, 0.0) << step;  // the windows still move
        other_learn_max = std::max(other_learn_max, r.learn_time_s);
      }
      sim.Step(u);
    }
    EXPECT_GE(iterating_stages, 4);
    // Fitting the hyperparameters of eight GPs costs more than any stage's
    // window update.
    if (learning) {
      EXPECT_GT(fit_stage_learn, other_learn_max);
    }
  }
  // A stage that falls back before any solve: its own time, no phase.
  MpcController controller(VanillaOptions());
  std::string error;
  ASSERT_TRUE(controller.Reset(s, &error)) << error;
  Simulator sim(s, 0);
  Observation obs = sim.Observe();
  obs.ego[kV] = NAN;
  StageReport r;
  controller.Compute({obs}, &r);
  EXPECT_TRUE(r.fallback);
  EXPECT_GT(r.solve_time_s, 0.0);
  EXPECT_EQ(r.solver_time_s, 0.0);
  EXPECT_EQ(r.forecast_time_s, 0.0);
  EXPECT_EQ(r.evaluation_time_s, 0.0);
  EXPECT_EQ(r.linear_solver_time_s, -1.0);
}

TEST(Methods, ParsesPresetsCombinationsAndRejectsUnknownParts) {
  MethodSpec spec;
  std::string error;
  ASSERT_TRUE(ParseMethod("dr-ut-mpc", &spec, &error)) << error;
  EXPECT_EQ(spec.propagation, "ut");
  EXPECT_EQ(spec.risk, "dr_cvar_bound");
  EXPECT_TRUE(spec.learning);
  ASSERT_TRUE(
      ParseMethod("montecarlo/cvar_empirical/ceres_penalty", &spec, &error))
      << error;
  EXPECT_EQ(spec.solver, "ceres_penalty");
  EXPECT_FALSE(ParseMethod("ut/no_such_risk/ceres_al", &spec, &error));
  EXPECT_NE(error.find("no_such_risk"), std::string::npos);
  EXPECT_FALSE(ParseMethod("dr-ut-mpc@nosolver", &spec, &error));
  EXPECT_NE(error.find("nosolver"), std::string::npos);
  EXPECT_FALSE(ParseMethod("banana", &spec, &error));
  EXPECT_NE(error.find("banana"), std::string::npos);
}

TEST(Methods, ParsesAnIterationBudgetAfterTheSolver) {
  MethodSpec spec;
  std::string error;
  ASSERT_TRUE(ParseMethod("dr-ut-mpc@sqp:2", &spec, &error)) << error;
  EXPECT_EQ(spec.solver, "sqp");
  EXPECT_EQ(spec.max_iterations, 2);
  ASSERT_TRUE(ParseMethod("ut/cvar_moment/ceres_al:15", &spec, &error))
      << error;
  EXPECT_EQ(spec.solver, "ceres_al");
  EXPECT_EQ(spec.max_iterations, 15);
  ASSERT_TRUE(ParseMethod("dr-ut-mpc@sqp", &spec, &error)) << error;
  EXPECT_EQ(spec.max_iterations, 0);
  for (const char* bad :
       {"dr-ut-mpc@sqp:", "dr-ut-mpc@sqp:0", "dr-ut-mpc@sqp:-1",
        "dr-ut-mpc@sqp:2x", "ut/mean/sqp:9999999", "dr-ut-mpc@nosolver:3"}) {
    EXPECT_FALSE(ParseMethod(bad, &spec, &error)) << bad;
    EXPECT_FALSE(error.empty()) << bad;
  }
}

TEST(Methods, GivesTheControllerTheIterationBudget) {
  // Over the first 40 steps of the intersection some solves take several SQP
  // iterations; with a budget of one, none takes more.
  const Scenario s = Load("intersection_left_turn");
  std::string error;
  int most[2];
  const char* methods[2] = {"dr-ut-mpc@sqp:1", "dr-ut-mpc@sqp:6"};
  for (int i = 0; i < 2; ++i) {
    MethodSpec spec;
    ASSERT_TRUE(ParseMethod(methods[i], &spec, &error)) << error;
    auto controller = CreateController(spec, &error);
    ASSERT_NE(controller, nullptr) << error;
    ASSERT_TRUE(controller->Reset(s, &error)) << error;
    Simulator sim(s, 0);
    std::vector<Observation> history;
    most[i] = 0;
    for (int step = 0; step < 40; ++step) {
      history.push_back(sim.Observe());
      StageReport report;
      const Input u = controller->Compute(history, &report);
      ASSERT_TRUE(u.allFinite());
      most[i] = std::max(most[i], report.iterations);
      sim.Step(u);
    }
  }
  EXPECT_EQ(most[0], 1);
  EXPECT_GT(most[1], 1);
  EXPECT_LE(most[1], 6);
}

// The settings' feature maps reach the learned models: without the position
// the ego residual's GP sees 4 features, not the paper's 6, and the
// obstacles' GPs see [cos phi, sin phi, v] of the states they were fitted to.
TEST(Methods, GivesTheLearnedModelsTheFeatureMapsOfTheSettings) {
  const Scenario s = Load("intersection_left_turn");
  std::string error;
  for (const bool study : {false, true}) {
    MethodSpec spec;
    ASSERT_TRUE(ParseMethod("dr-ut-mpc@sqp:2", &spec, &error)) << error;
    if (study) {
      spec.settings.ego_features = "ego_position_free";
      spec.settings.obstacle_features = "obstacle_heading_trig";
    }
    auto controller = CreateController(spec, &error);
    ASSERT_NE(controller, nullptr) << error;
    auto* mpc = dynamic_cast<MpcController*>(controller.get());
    ASSERT_NE(mpc, nullptr);
    ASSERT_TRUE(controller->Reset(s, &error)) << error;
    Simulator sim(s, 0);
    std::vector<Observation> history;
    while (!mpc->learning_active() && history.size() < 60) {
      history.push_back(sim.Observe());
      StageReport report;
      sim.Step(controller->Compute(history, &report));
    }
    ASSERT_TRUE(mpc->learning_active());
    EXPECT_EQ(mpc->ego_model()->gp().NumInputs(), study ? 4 : 6);
    // The newest obstacle input: the state before the newest observation.
    const GaussianProcess& gp = mpc->obstacle_model(0).gp();
    ASSERT_EQ(gp.NumInputs(), 3);
    const ObstacleState& xi = history[history.size() - 2].obstacles[0];
    const Eigen::Vector3d expected =
        study ? Eigen::Vector3d(std::cos(xi[2]), std::sin(xi[2]), xi[3])
              : Eigen::Vector3d(xi[0], xi[1], xi[3]);
    const Eigen::VectorXd newest = gp.Inputs().bottomRows(1).transpose();
    EXPECT_LT((newest - expected).norm(), 1e-12) << newest.transpose();
  }
}

// The hyperparameter fits at the window fill (step 50) on three threads: the
// same inputs to the bit as on one, over the fill and the stages after it.
TEST(Methods, GivesTheSameClosedLoopForAnyNumberOfLearningThreads) {
  const Scenario s = Load("intersection_left_turn");
  std::string error;
  std::vector<Input> inputs[2];
  double most_learn_s[2] = {0.0, 0.0};
  for (int i = 0; i < 2; ++i) {
    MethodSpec spec;
    ASSERT_TRUE(ParseMethod("dr-ut-mpc@sqp:2", &spec, &error)) << error;
    spec.learning_threads = i == 0 ? 1 : 3;
    auto controller = CreateController(spec, &error);
    ASSERT_NE(controller, nullptr) << error;
    ASSERT_TRUE(controller->Reset(s, &error)) << error;
    Simulator sim(s, 0);
    std::vector<Observation> history;
    for (int step = 0; step < 56; ++step) {
      history.push_back(sim.Observe());
      StageReport report;
      inputs[i].push_back(controller->Compute(history, &report));
      most_learn_s[i] = std::max(most_learn_s[i], report.learn_time_s);
      sim.Step(inputs[i].back());
    }
  }
  for (size_t k = 0; k < inputs[0].size(); ++k) {
    EXPECT_EQ(inputs[1][k][0], inputs[0][k][0]) << "step " << k;
    EXPECT_EQ(inputs[1][k][1], inputs[0][k][1]) << "step " << k;
  }
  // The fit happened within these steps (tens of milliseconds, against
  // microseconds for a window update).
  EXPECT_GT(most_learn_s[0], 1e-3);
  EXPECT_GT(most_learn_s[1], 1e-3);
  MethodSpec none;
  ASSERT_TRUE(ParseMethod("dr-ut-mpc", &none, &error)) << error;
  none.learning_threads = 0;
  EXPECT_EQ(CreateController(none, &error), nullptr);
  EXPECT_NE(error.find("num_threads must be >= 1"), std::string::npos) << error;
}

// Ceres' cubic line search needs sensitivities at every candidate, so
// nearly all of a stage's evaluations carry them; with bisection most
// candidates are evaluated for their values alone.
TEST(Methods, CountsTheEvaluationsWithSensitivitiesOfEachStage) {
  const Scenario s = Load("intersection_left_turn");
  std::string error;
  for (const std::string interpolation : {"cubic", "bisection"}) {
    MethodSpec spec;
    ASSERT_TRUE(ParseMethod("dr-ut-mpc", &spec, &error)) << error;
    spec.settings.ceres.line_search_interpolation = interpolation;
    auto controller = CreateController(spec, &error);
    ASSERT_NE(controller, nullptr) << error;
    ASSERT_TRUE(controller->Reset(s, &error)) << error;
    Simulator sim(s, 0);
    std::vector<Observation> history;
    int evaluations = 0, with_sensitivities = 0;
    for (int step = 0; step < 20; ++step) {
      history.push_back(sim.Observe());
      StageReport report;
      const Input u = controller->Compute(history, &report);
      ASSERT_TRUE(u.allFinite());
      EXPECT_GT(report.jacobian_evaluations, 0) << step;
      EXPECT_LE(report.jacobian_evaluations, report.evaluations) << step;
      evaluations += report.evaluations;
      with_sensitivities += report.jacobian_evaluations;
      sim.Step(u);
    }
    // (Measured: cubic 1 of 91 value-only, bisection 58 of 128.)
    const int values_only = evaluations - with_sensitivities;
    if (interpolation == "cubic") {
      EXPECT_LE(values_only, 0.05 * evaluations) << values_only;
    } else {
      EXPECT_GE(values_only, 0.25 * evaluations) << values_only;
    }
  }
}

TEST(Methods, RejectsAnUnknownCeresSettingNamingTheField) {
  const std::vector<std::pair<std::function<void(CeresSettings*)>, std::string>>
      cases = {
          {[](CeresSettings* c) { c->line_search_interpolation = "wolfe"; },
           "ceres_line_search_interpolation"},
          {[](CeresSettings* c) { c->trust_region = "newton"; },
           "trust_region"},
          {[](CeresSettings* c) { c->linear_solver = "sparse_schur"; },
           "linear_solver"}};
  EXPECT_TRUE(CeresSettings().IsValid(nullptr));
  for (const auto& [change, field] : cases) {
    MethodSpec spec;
    std::string error;
    ASSERT_TRUE(ParseMethod("dr-ut-mpc", &spec, &error)) << error;
    change(&spec.settings.ceres);
    EXPECT_FALSE(spec.settings.ceres.IsValid(&error));
    EXPECT_NE(error.find(field), std::string::npos) << error;
    error.clear();
    EXPECT_EQ(CreateController(spec, &error), nullptr) << field;
    EXPECT_NE(error.find(field), std::string::npos) << error;
  }
}

TEST(Methods, ChecksEverySettingOfAStudyAndNamesItFirst) {
  const std::vector<
      std::pair<std::function<void(MethodSettings*)>, std::string>>
      cases = {
          {[](MethodSettings* m) { m->epsilon = 1.0; }, "epsilon: "},
          {[](MethodSettings* m) { m->epsilon = NAN; }, "epsilon: "},
          {[](MethodSettings* m) { m->theta = -0.5; }, "theta: "},
          {[](MethodSettings* m) { m->min_lengthscale = -1.0; },
           "min_lengthscale "},
          {[](MethodSettings* m) { m->min_lengthscale = INFINITY; },
           "min_lengthscale "},
          {[](MethodSettings* m) { m->ceres.trust_region = "newton"; },
           "ceres: "},
          {[](MethodSettings* m) { m->sqp_qp_solver = "simplex"; },
           "sqp_qp_solver: "},
          {[](MethodSettings* m) { m->fit_delay = -2; }, "fit_delay "},
          {[](MethodSettings* m) { m->refit_every = -1; }, "refit_every "},
          {[](MethodSettings* m) { m->refit_models = "map"; }, "refit_models "},
          {[](MethodSettings* m) { m->ego_features = "obstacle_xyv"; },
           "ego_features: "},
          {[](MethodSettings* m) { m->obstacle_features = "none"; },
           "obstacle_features: "},
          {[](MethodSettings* m) {
             m->refit_every = 4;
             m->fit_delay = 4;
           },
           "fit_delay (4) must be below refit_every (4)"}};
  std::string error;
  EXPECT_TRUE(MethodSettings().IsValid(&error)) << error;
  MethodSettings study;  // every field away from its default, all valid
  study.epsilon = 0.9;
  study.theta = 0.0;
  study.min_lengthscale = 1.0;
  study.ceres.linear_solver = "dense_normal_cholesky";
  study.sqp_qp_solver = "interior_point";
  study.shift_multipliers = true;
  study.fit_delay = 3;
  study.refit_every = 4;
  study.refit_models = "obstacles";
  study.ego_features = "ego_position_free";
  study.obstacle_features = "obstacle_heading_trig";
  EXPECT_TRUE(study.IsValid(&error)) << error;
  for (const auto& [change, prefix] : cases) {
    MethodSpec spec;
    ASSERT_TRUE(ParseMethod("dr-ut-mpc@sqp", &spec, &error)) << error;
    change(&spec.settings);
    error.clear();
    EXPECT_FALSE(spec.settings.IsValid(&error)) << prefix;
    EXPECT_EQ(error.rfind(prefix, 0), 0u) << error;
    // The controller refuses the same settings.
    EXPECT_EQ(CreateController(spec, &error), nullptr) << prefix;
  }
}

// ceres_al that records the warm start each solve receives and the one it
// hands back to the controller.
struct WarmStartLog {
  std::vector<SolverWarmStart> received, returned;
};
WarmStartLog* warm_start_log = nullptr;

class RecordingSolver final : public NlpSolver {
 public:
  explicit RecordingSolver(const NlpSolverOptions& options)
      : inner_(CreateNlpSolver("ceres_al", options, nullptr)) {}
  std::string name() const override { return "recording_ceres_al"; }
  SolverSummary Solve(const NlpProblem& problem, double* z,
                      SolverWarmStart* warm) const override {
    if (warm_start_log != nullptr) warm_start_log->received.push_back(*warm);
    const SolverSummary summary = inner_->Solve(problem, z, warm);
    if (warm_start_log != nullptr) warm_start_log->returned.push_back(*warm);
    return summary;
  }

 private:
  std::unique_ptr<NlpSolver> inner_;
};

// The multipliers of a K-stage problem with J obstacles, from values laid
// out as MpcProblem's constraints (J per stage, then 2 lane rows per stage),
// one stage earlier.
Eigen::VectorXd OneStageEarlier(const Eigen::VectorXd& v, int K) {
  const int J = static_cast<int>(v.size()) / K - 2;
  Eigen::VectorXd out = v;
  for (int k = 0; k + 1 < K; ++k) {
    for (int j = 0; j < J; ++j) out[k * J + j] = v[(k + 1) * J + j];
    for (int i = 0; i < 2; ++i) {
      out[J * K + 2 * k + i] = v[J * K + 2 * (k + 1) + i];
    }
  }
  return out;
}

// With shift_multipliers each solve starts from the multipliers the solve
// before returned, one stage earlier; without, at their own index. Either
// way the penalty carries over, and a solve the controller did not accept
// passes nothing on.
TEST(MpcController, ShiftsTheWarmStartMultipliersByOneStageWhenAsked) {
  static const bool registered =
      RegisterNlpSolver("recording_ceres_al", [](const NlpSolverOptions& o) {
        return std::make_unique<RecordingSolver>(o);
      });
  ASSERT_TRUE(registered);
  const Scenario s = Load("intersection_left_turn");
  const int K = 10;
  for (const bool shift : {false, true}) {
    MpcController::Options o;  // dr-ut-mpc
    o.solver = "recording_ceres_al";
    o.window = 5;
    o.problem.horizon = K;
    o.shift_multipliers = shift;
    MpcController controller(o);
    std::string error;
    ASSERT_TRUE(controller.Reset(s, &error)) << error;
    WarmStartLog log;
    warm_start_log = &log;
    Simulator sim(s, 0);
    std::vector<Observation> history;
    for (int step = 0; step < 60; ++step) {
      history.push_back(sim.Observe());
      StageReport report;
      const Input u = controller.Compute(history, &report);
      ASSERT_TRUE(u.allFinite());
      sim.Step(u);
    }
    warm_start_log = nullptr;
    ASSERT_EQ(log.received.size(), log.returned.size());
    int carried = 0, moved = 0;
    for (size_t t = 1; t < log.received.size(); ++t) {
      const SolverWarmStart& in = log.received[t];
      const SolverWarmStart& before = log.returned[t - 1];
      if (in.multipliers.size() == 0) continue;  // not accepted, or the first
      ASSERT_EQ(in.multipliers.size(), before.multipliers.size()) << t;
      EXPECT_EQ(in.penalty, before.penalty) << t;
      const Eigen::VectorXd expected =
          shift ? OneStageEarlier(before.multipliers, K) : before.multipliers;
      EXPECT_EQ(in.multipliers, expected) << t;
      ++carried;
      if (in.multipliers != before.multipliers) ++moved;
    }
    // Most stages pass their multipliers on (measured: 59 of 60); shifted,
    // those of the stages where the crossing car's constraints bind move (9).
    EXPECT_GE(carried, 40) << shift;
    if (shift) {
      EXPECT_GE(moved, 3);
    } else {
      EXPECT_EQ(moved, 0);
    }
  }
}

// The log-hyperparameters of every output of a GP, one after the other.
Eigen::VectorXd LogHyperparameters(const GaussianProcess& gp) {
  std::vector<double> all;
  for (const GpHyperparameters& h : gp.hyperparameters()) {
    const Eigen::VectorXd log = h.ToLog();
    all.insert(all.end(), log.data(), log.data() + log.size());
  }
  return Eigen::Map<const Eigen::VectorXd>(all.data(), all.size());
}

// Whether two controllers' learned models hold the same hyperparameters and
// predict the same, to the bit: the ego residual at the ego's state and
// input, the obstacles' at their states.
void ExpectSameEgoModel(const MpcController& a, const MpcController& b,
                        const Observation& obs) {
  EXPECT_EQ(LogHyperparameters(a.ego_model()->gp()),
            LogHyperparameters(b.ego_model()->gp()));
  double xu[6];
  for (int i = 0; i < 4; ++i) xu[i] = obs.ego[i];
  xu[4] = obs.last_input[0];
  xu[5] = obs.last_input[1];
  double mean[2][4], var[2][4];
  ASSERT_TRUE(a.ego_model()->Predict(xu, mean[0], var[0], nullptr, nullptr));
  ASSERT_TRUE(b.ego_model()->Predict(xu, mean[1], var[1], nullptr, nullptr));
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(mean[1][i], mean[0][i]) << "ego output " << i;
    EXPECT_EQ(var[1][i], var[0][i]) << "ego output " << i;
  }
}

void ExpectSameObstacleModels(const MpcController& a, const MpcController& b,
                              const Observation& obs) {
  ASSERT_EQ(a.num_obstacle_models(), b.num_obstacle_models());
  double mean[2][4], var[2][4];
  for (int j = 0; j < a.num_obstacle_models(); ++j) {
    EXPECT_EQ(LogHyperparameters(a.obstacle_model(j).gp()),
              LogHyperparameters(b.obstacle_model(j).gp()));
    ASSERT_TRUE(a.obstacle_model(j).Predict(obs.obstacles[j].data(), mean[0],
                                            var[0], nullptr, nullptr));
    ASSERT_TRUE(b.obstacle_model(j).Predict(obs.obstacles[j].data(), mean[1],
                                            var[1], nullptr, nullptr));
    for (int i = 0; i < 4; ++i) {
      EXPECT_EQ(mean[1][i], mean[0][i]) << "obstacle " << j << " output " << i;
      EXPECT_EQ(var[1][i], var[0][i]) << "obstacle " << j << " output " << i;
    }
  }
}

void ExpectSameModels(const MpcController& a, const MpcController& b,
                      const Observation& obs) {
  ExpectSameEgoModel(a, b, obs);
  ExpectSameObstacleModels(a, b, obs);
}

// The oracle of a fit in the background is the same fit within its stage: a
// controller with fit_delay = D reads the history a synchronous one drives,
// and must hold, D stages after each fit started, the models the synchronous
// one holds then, to the bit.
TEST(MpcController, TakesUpABackgroundFitAtItsStageAsTheFitWithinTheStage) {
  const Scenario s = Load("intersection_left_turn");
  constexpr int kWindow = 20, kDelay = 3, kRefit = 8;
  MpcController::Options o;  // dr-ut-mpc, with a cheaper solve and window
  o.solver = "sqp";
  o.solver_options.max_iterations = 2;
  o.window = kWindow;
  o.refit_every = kRefit;
  MpcController sync(o);
  o.fit_delay = kDelay;
  MpcController delayed(o);
  std::string error;
  ASSERT_TRUE(sync.Reset(s, &error)) << error;
  ASSERT_TRUE(delayed.Reset(s, &error)) << error;
  Simulator sim(s, 0);
  std::vector<Observation> history;
  int fill = -1;  // the stage at which the synchronous controller first fits
  Eigen::VectorXd first_fit, refit;
  for (int step = 0; step < kWindow + kRefit + kDelay + 2; ++step) {
    history.push_back(sim.Observe());
    StageReport report, delayed_report;
    const Input u = sync.Compute(history, &report);
    ASSERT_TRUE(delayed.Compute(history, &delayed_report).allFinite());
    EXPECT_EQ(delayed_report.message.find("fit"), std::string::npos)
        << delayed_report.message;
    if (fill < 0 && sync.learning_active()) {
      fill = step;
      first_fit = LogHyperparameters(sync.ego_model()->gp());
    }
    if (fill >= 0 && step == fill + kRefit) {
      refit = LogHyperparameters(sync.ego_model()->gp());
      EXPECT_NE(refit, first_fit);  // the refit learned something new
    }
    // Until the first fit is due the delayed controller drives the nominal
    // MPC; from then on it learns.
    const bool due = fill >= 0 && step >= fill + kDelay;
    EXPECT_EQ(delayed.learning_active(), due) << step;
    EXPECT_EQ(delayed_report.learning, due) << step;
    if (fill >= 0 &&
        (step == fill + kDelay || step == fill + kRefit + kDelay)) {
      ExpectSameModels(sync, delayed, history.back());
    }
    // Between a refit and its due stage it keeps the hyperparameters it had.
    if (fill >= 0 && step > fill + kRefit && step < fill + kRefit + kDelay) {
      EXPECT_EQ(LogHyperparameters(delayed.ego_model()->gp()), first_fit)
          << step;
    }
    sim.Step(u);
  }
  EXPECT_EQ(fill, kWindow);
}

// A refit of only the ego residual, or only the obstacles, leaves the other
// models as the single fit has them: controllers that read the history a
// single-fit one drives hold, after the refit, its models for what they do
// not refit, and those of a refit of all for what they do, to the bit;
// taken up in the background they are those of the refit within its stage.
TEST(MpcController, RefitsOnlyTheModelsItIsAskedTo) {
  const Scenario s = Load("intersection_left_turn");
  constexpr int kWindow = 20, kRefit = 8, kDelay = 3;
  MpcController::Options o;
  o.solver = "sqp";
  o.solver_options.max_iterations = 2;
  o.window = kWindow;
  MpcController once(o);
  o.refit_every = kRefit;
  MpcController all(o);
  o.refit_models = "ego";
  MpcController ego(o);
  o.fit_delay = kDelay;
  MpcController ego_delayed(o);
  o.fit_delay = 0;
  o.refit_models = "obstacles";
  MpcController obstacles(o);
  std::string error;
  for (MpcController* c : {&once, &all, &ego, &ego_delayed, &obstacles}) {
    ASSERT_TRUE(c->Reset(s, &error)) << error;
  }
  Simulator sim(s, 0);
  std::vector<Observation> history;
  int fill = -1;
  for (int step = 0; step < kWindow + kRefit + kDelay + 2; ++step) {
    history.push_back(sim.Observe());
    StageReport report;
    const Input u = once.Compute(history, &report);
    for (MpcController* c : {&all, &ego, &ego_delayed, &obstacles}) {
      ASSERT_TRUE(c->Compute(history, &report).allFinite()) << step;
    }
    if (fill < 0 && once.learning_active()) fill = step;
    const Observation& obs = history.back();
    if (fill >= 0 && step >= fill + kRefit) {
      // The refit of all learned new hyperparameters for every model.
      EXPECT_NE(LogHyperparameters(all.ego_model()->gp()),
                LogHyperparameters(once.ego_model()->gp()));
      EXPECT_NE(LogHyperparameters(all.obstacle_model(0).gp()),
                LogHyperparameters(once.obstacle_model(0).gp()));
      ExpectSameEgoModel(all, ego, obs);
      ExpectSameObstacleModels(once, ego, obs);
      ExpectSameEgoModel(once, obstacles, obs);
      ExpectSameObstacleModels(all, obstacles, obs);
    }
    if (fill >= 0 && step == fill + kRefit + kDelay) {
      ExpectSameModels(ego, ego_delayed, obs);
    }
    sim.Step(u);
  }
  EXPECT_EQ(fill, kWindow);
}

// Whatever the background thread's speed (here: its fit on one thread or
// on three), the delayed controller drives the same closed loop; an
// obstacle that jumps while the fit runs discards it, and learning starts
// again once the obstacle's window has filled anew.
TEST(MpcController, GivesTheSameClosedLoopWhateverTheBackgroundFitsSpeed) {
  const Scenario s = Load("intersection_left_turn");
  constexpr int kWindow = 12, kDelay = 4, kJump = kWindow + 2;
  std::vector<Input> inputs[2];
  std::vector<bool> learning[2];
  for (int i = 0; i < 2; ++i) {
    MpcController::Options o;
    o.solver = "sqp";
    o.solver_options.max_iterations = 2;
    o.window = kWindow;
    o.fit_delay = kDelay;
    o.ego_gp.hyperparameter_fit.num_threads = i == 0 ? 1 : 3;
    o.obstacle_gp.hyperparameter_fit.num_threads = i == 0 ? 1 : 3;
    MpcController controller(o);
    std::string error;
    ASSERT_TRUE(controller.Reset(s, &error)) << error;
    Simulator sim(s, 0);
    std::vector<Observation> history;
    for (int step = 0; step < 2 * kWindow + kDelay + 6; ++step) {
      history.push_back(sim.Observe());
      // The tracker loses the car at kJump and finds it 20 m on.
      if (step >= kJump) history.back().obstacles[0][0] += 20.0;
      StageReport report;
      inputs[i].push_back(controller.Compute(history, &report));
      learning[i].push_back(controller.learning_active());
      ASSERT_TRUE(inputs[i].back().allFinite());
      sim.Step(inputs[i].back());
    }
  }
  for (size_t k = 0; k < inputs[0].size(); ++k) {
    EXPECT_EQ(inputs[1][k][0], inputs[0][k][0]) << "step " << k;
    EXPECT_EQ(inputs[1][k][1], inputs[0][k][1]) << "step " << k;
    // The first fit started at the fill (stage kWindow) was discarded at the
    // jump; the obstacle's window fills again kWindow stages after it, and
    // that fit is due kDelay stages later.
    const int k_learns = kJump + kWindow + kDelay;
    EXPECT_EQ(learning[0][k], static_cast<int>(k) >= k_learns) << "step " << k;
  }
}

TEST(MpcControllerOptions, RejectsAFitDelayBelowZeroOrNotBelowTheRefitPeriod) {
  MpcController::Options o;
  std::string error;
  o.fit_delay = -1;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("fit_delay must be >= 0"), std::string::npos) << error;
  o.fit_delay = 5;
  EXPECT_TRUE(o.IsValid(&error)) << error;
  o.refit_every = 5;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("must be below refit_every"), std::string::npos)
      << error;
  o.refit_every = 6;
  EXPECT_TRUE(o.IsValid(&error)) << error;
}

TEST(MpcControllerOptions, RejectsRefitModelsOtherThanAllEgoOrObstacles) {
  MpcController::Options o;
  std::string error;
  for (const char* models : {"all", "ego", "obstacles"}) {
    o.refit_models = models;
    EXPECT_TRUE(o.IsValid(&error)) << models << ": " << error;
  }
  for (const char* models : {"", "obstacle", "Ego", "ego,obstacles"}) {
    o.refit_models = models;
    EXPECT_FALSE(o.IsValid(&error)) << models;
    EXPECT_NE(error.find("refit_models must be all, ego or obstacles"),
              std::string::npos)
        << error;
  }
}

TEST(MpcControllerOptions, RejectsAWindowBelowTwo) {
  MpcController::Options o;
  o.window = 1;
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("window"), std::string::npos);
}

}  // namespace
}  // namespace riskmpc
