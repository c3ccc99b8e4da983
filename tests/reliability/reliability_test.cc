// Fault table of docs/reliability.md: one test per fault. Each checks that the
// library reports the fault (an error naming what was wrong) or applies its
// documented fallback, and that no control it returns is ever non-finite.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "riskmpc/core/closed_loop.h"
#include "riskmpc/core/kinematic_bicycle.h"
#include "riskmpc/core/path_follower.h"
#include "riskmpc/core/reference_path.h"
#include "riskmpc/core/safety_loss.h"
#include "riskmpc/core/scenario.h"
#include "riskmpc/core/simulator.h"
#include "riskmpc/learning/gaussian_process.h"
#include "riskmpc/propagation/propagator.h"
#include "riskmpc/propagation/unscented_transform.h"
#include "riskmpc/risk/risk_measure.h"
#include "riskmpc/solvers/methods.h"
#include "riskmpc/solvers/mpc_controller.h"
#include "riskmpc/solvers/mpc_problem.h"
#include "riskmpc/solvers/nlp_problem.h"
#include "riskmpc/solvers/nlp_solver.h"

namespace riskmpc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

Scenario Load(const std::string& name) {
  std::string error;
  std::optional<Scenario> s = LoadScenario(name, &error);
  EXPECT_TRUE(s.has_value()) << error;
  return s.value_or(Scenario());
}

std::unique_ptr<Controller> MakeController(const std::string& method) {
  MethodSpec spec;
  std::string error;
  EXPECT_TRUE(ParseMethod(method, &spec, &error)) << error;
  std::unique_ptr<Controller> c = CreateController(spec, &error);
  EXPECT_TRUE(c) << error;
  return c;
}

// dr-ut-mpc with a window of M = 10 transitions instead of 50, so that the
// learned phase of Algorithm 1 starts at step 10 and the tests stay short;
// every other preset as ParseMethod builds it.
std::unique_ptr<Controller> MakeFastController(const std::string& method) {
  if (method == "dr-ut-mpc") {
    MpcController::Options o;
    o.window = 10;
    return std::make_unique<MpcController>(o);
  }
  return MakeController(method);
}

// A controller that corrupts the observation it hands to the wrapped one at
// chosen steps, and records every control the wrapped one returns: the
// closed loop then exercises the fault exactly as a bad sensor would.
class CorruptingController final : public Controller {
 public:
  using Corruption = std::function<void(Observation*)>;
  CorruptingController(std::unique_ptr<Controller> inner, int first, int last,
                       Corruption corrupt)
      : inner_(std::move(inner)),
        first_(first),
        last_(last),
        corrupt_(std::move(corrupt)) {}
  std::string name() const override { return inner_->name(); }
  bool Reset(const Scenario& s, std::string* error) override {
    controls_.clear();
    fallbacks_in_window_ = 0;
    return inner_->Reset(s, error);
  }
  Input Compute(const std::vector<Observation>& history,
                StageReport* report) override {
    std::vector<Observation> h = history;
    const int step = h.back().step;
    const bool bad = step >= first_ && step <= last_;
    if (bad) corrupt_(&h.back());
    const Input u = inner_->Compute(h, report);
    controls_.push_back(u);
    if (bad && report->fallback) ++fallbacks_in_window_;
    return u;
  }
  const std::vector<Input>& controls() const { return controls_; }
  int fallbacks_in_window() const { return fallbacks_in_window_; }

 private:
  std::unique_ptr<Controller> inner_;
  int first_, last_;
  Corruption corrupt_;
  std::vector<Input> controls_;
  int fallbacks_in_window_ = 0;
};

bool AllFinite(const std::vector<Input>& controls) {
  for (const Input& u : controls) {
    if (!u.allFinite()) return false;
  }
  return true;
}

// ---------------------------------------------------------------------------
// NaN or Inf in an observation.

struct ObservationFault {
  const char* name;
  void (*apply)(Observation*);
};

const ObservationFault kObservationFaults[] = {
    {"ego x NaN", [](Observation* o) { o->ego[kX] = kNaN; }},
    {"ego speed Inf", [](Observation* o) { o->ego[kV] = kInf; }},
    {"ego heading -Inf", [](Observation* o) { o->ego[kPhi] = -kInf; }},
    {"last input NaN", [](Observation* o) { o->last_input[kSteer] = kNaN; }},
    {"obstacle x NaN", [](Observation* o) { o->obstacles[0][kX] = kNaN; }},
    {"obstacle v Inf", [](Observation* o) { o->obstacles[0][kV] = kInf; }},
};

TEST(MpcController, ReturnsAFiniteFallbackForEveryNonFiniteObservation) {
  const Scenario s = Load("static_obstacle");
  for (const char* method : {"vanilla-mpc", "dr-ut-mpc"}) {
    for (const ObservationFault& f : kObservationFaults) {
      std::unique_ptr<Controller> c = MakeController(method);
      std::string error;
      ASSERT_TRUE(c->Reset(s, &error)) << error;
      Simulator sim(s, 0);
      Observation obs = sim.Observe();
      f.apply(&obs);
      StageReport report;
      const Input u = c->Compute({obs}, &report);
      EXPECT_TRUE(u.allFinite()) << method << ", " << f.name;
      EXPECT_TRUE(report.fallback) << method << ", " << f.name;
      EXPECT_TRUE(Contains(report.message, "non-finite"))
          << method << ", " << f.name << ": " << report.message;
      InputLimits limits;
      EXPECT_TRUE(limits.Contains(u, Input::Zero()))
          << method << ", " << f.name << ": " << u.transpose();
    }
  }
}

TEST(RunClosedLoop, GoesOnThroughNonFiniteObservationsWithFiniteControls) {
  const Scenario s = Load("static_obstacle");
  for (const char* method : {"vanilla-mpc", "dr-ut-mpc"}) {
    for (const ObservationFault& f : kObservationFaults) {
      // Steps 15..17: after the window of dr-ut-mpc has filled (M = 10), so
      // the learned models see the fault too.
      CorruptingController c(MakeFastController(method), 15, 17, f.apply);
      RunOptions options;
      options.steps = 25;
      RunMetrics m;
      std::string error;
      ASSERT_TRUE(RunClosedLoop(s, &c, options, &m, &error))
          << method << ", " << f.name << ": " << error;
      EXPECT_EQ(m.steps, 25);
      EXPECT_TRUE(AllFinite(c.controls())) << method << ", " << f.name;
      EXPECT_EQ(m.replaced_controls, 0) << method << ", " << f.name;
      EXPECT_EQ(c.fallbacks_in_window(), 3) << method << ", " << f.name;
      EXPECT_GE(m.fallback_stages, 3) << method << ", " << f.name;
      EXPECT_FALSE(m.collided) << method << ", " << f.name;
    }
  }
}

// ---------------------------------------------------------------------------
// An obstacle that disappears or jumps.

TEST(RunClosedLoop, GoesOnWhenAnObstacleDisappearsFromTheObservation) {
  const Scenario s = Load("intersection_left_turn");
  for (const char* method : {"vanilla-mpc", "dr-ut-mpc"}) {
    // The first agent is missing for steps 12..20: the obstacle windows of
    // dr-ut-mpc were filled with a different number of obstacles.
    CorruptingController c(MakeFastController(method), 12, 20,
                           [](Observation* o) {
                             if (!o->obstacles.empty())
                               o->obstacles.erase(o->obstacles.begin());
                           });
    RunOptions options;
    options.steps = 35;
    RunMetrics m;
    std::string error;
    ASSERT_TRUE(RunClosedLoop(s, &c, options, &m, &error))
        << method << ": " << error;
    EXPECT_EQ(m.steps, 35);
    EXPECT_TRUE(AllFinite(c.controls())) << method;
    EXPECT_EQ(m.replaced_controls, 0) << method;
  }
}

TEST(RunClosedLoop, GoesOnWhenAnObstacleJumpsMoreThanTenMetres) {
  const Scenario s = Load("intersection_left_turn");
  for (const char* method : {"vanilla-mpc", "dr-ut-mpc"}) {
    // One observation 15 m off: the next transition jumps twice.
    CorruptingController c(MakeFastController(method), 20, 20,
                           [](Observation* o) { o->obstacles[0][kX] += 15.0; });
    RunOptions options;
    options.steps = 35;
    RunMetrics m;
    std::string error;
    ASSERT_TRUE(RunClosedLoop(s, &c, options, &m, &error))
        << method << ": " << error;
    EXPECT_TRUE(AllFinite(c.controls())) << method;
    EXPECT_EQ(m.replaced_controls, 0) << method;
    EXPECT_FALSE(m.collided) << method;
  }
}

TEST(MpcController, ReportsAnObstacleJumpAndKeepsItOutOfTheWindow) {
  const Scenario s = Load("intersection_left_turn");
  std::unique_ptr<Controller> c = MakeFastController("dr-ut-mpc");
  std::string error;
  ASSERT_TRUE(c->Reset(s, &error)) << error;
  Simulator sim(s, 0);
  std::vector<Observation> history;
  std::string messages;
  for (int t = 0; t < 20; ++t) {
    history.push_back(sim.Observe());
    if (t == 15) history.back().obstacles[0][kY] -= 12.0;
    StageReport report;
    const Input u = c->Compute(history, &report);
    ASSERT_TRUE(u.allFinite()) << "step " << t;
    messages += report.message;
    sim.Step(u);
  }
  EXPECT_TRUE(Contains(messages, "obstacle 0 jumped")) << messages;
}

// ---------------------------------------------------------------------------
// An empty or one-point reference path.

std::string RouteScenario(const std::string& route) {
  return "name: r\n"
         "ego:\n"
         "  start: [0, 0]\n"
         "  reference:\n"
         "    route:" +
         route +
         "\n"
         "agents:\n"
         "  - name: a\n"
         "    start: [0, 10]\n"
         "    speed: 1.0\n"
         "    route:\n"
         "      - straight: 20\n";
}

TEST(ScenarioLoader, RejectsAnEmptyOrZeroLengthRouteByKey) {
  std::string error;
  EXPECT_TRUE(
      ParseScenario(RouteScenario("\n      - straight: 30"), "ok.yaml", &error))
      << error;
  EXPECT_FALSE(ParseScenario(RouteScenario(" []"), "empty.yaml", &error));
  EXPECT_TRUE(Contains(error, "empty.yaml")) << error;
  EXPECT_TRUE(Contains(error, "ego.reference.route")) << error;
  EXPECT_FALSE(ParseScenario(RouteScenario("\n      - straight: 0"),
                             "zero.yaml", &error));
  EXPECT_TRUE(Contains(error, "straight")) << error;
  EXPECT_FALSE(
      ParseScenario(RouteScenario("\n      - arc: {radius: 0, angle_deg: 90}"),
                    "arc.yaml", &error));
  EXPECT_TRUE(Contains(error, "radius")) << error;
  EXPECT_FALSE(ParseScenario(RouteScenario(""), "none.yaml", &error));
  EXPECT_TRUE(Contains(error, "none.yaml")) << error;
}

// A scenario built in code can bypass the loader: a route with no segments,
// or one straight of length zero (a one-point path).
Scenario WithEgoRoute(std::vector<RouteSegment> segments) {
  Scenario s = Load("static_obstacle");
  s.ego.path.segments = std::move(segments);
  return s;
}

// A positive but tiny length passes the loader and collapses to one point.
TEST(ScenarioLoader, AcceptsATinyRouteWhoseControllersThenRefuseIt) {
  std::string error;
  std::optional<Scenario> s = ParseScenario(
      RouteScenario("\n      - straight: 1e-12"), "tiny.yaml", &error);
  ASSERT_TRUE(s) << error;
  EXPECT_TRUE(ReferencePath(*s).path().empty());
  PathFollower follower;
  EXPECT_FALSE(follower.Reset(*s, &error));
  EXPECT_TRUE(Contains(error, "empty")) << error;
  std::unique_ptr<Controller> mpc = MakeController("dr-ut-mpc");
  error.clear();
  EXPECT_FALSE(mpc->Reset(*s, &error));
  EXPECT_TRUE(Contains(error, "empty")) << error;
  RunOptions options;
  options.steps = 5;
  RunMetrics m;
  error.clear();
  EXPECT_FALSE(RunClosedLoop(*s, &follower, options, &m, &error));
  EXPECT_FALSE(error.empty());
}

TEST(RunClosedLoop, RejectsAScenarioWithoutAnEgoRoute) {
  const Scenario s = WithEgoRoute({});
  PathFollower follower;
  RunOptions options;
  options.steps = 5;
  RunMetrics m;
  std::string error;
  EXPECT_FALSE(RunClosedLoop(s, &follower, options, &m, &error));
  EXPECT_TRUE(Contains(error, "ego.reference.route")) << error;
}

TEST(ReferencePath, GivesFiniteReferencesOnAOnePointPath) {
  RouteSegment zero;
  zero.length = RandomValue::Fixed(0.0);
  const ReferencePath ref(WithEgoRoute({zero}));
  EXPECT_TRUE(ref.path().empty());  // what Reset of every controller checks
  // Still no out-of-bounds read (AddressSanitizer) and finite values.
  const std::vector<EgoState> h = ref.Horizon(EgoState(1.0, 2.0, 0.3, 4.0), 30);
  ASSERT_EQ(h.size(), 31u);
  for (const EgoState& p : h) EXPECT_TRUE(p.allFinite()) << p.transpose();
  EXPECT_TRUE(ref.Nearest(EgoState(1.0, 2.0, 0.3, 4.0)).allFinite());
}

TEST(RunClosedLoop, StopsCleanlyOrDrivesFinitelyOnAOnePointPath) {
  RouteSegment zero;
  zero.length = RandomValue::Fixed(0.0);
  const Scenario s = WithEgoRoute({zero});
  for (const char* method : {"path-follower", "vanilla-mpc", "dr-ut-mpc"}) {
    std::unique_ptr<Controller> inner;
    if (std::string(method) == "path-follower") {
      inner = std::make_unique<PathFollower>();
    } else {
      inner = MakeFastController(method);
    }
    CorruptingController c(std::move(inner), -1, -1, [](Observation*) {});
    RunOptions options;
    options.steps = 20;
    RunMetrics m;
    std::string error;
    const bool ok = RunClosedLoop(s, &c, options, &m, &error);
    if (!ok) {
      EXPECT_FALSE(error.empty()) << method;
    } else {
      EXPECT_TRUE(AllFinite(c.controls())) << method;
      EXPECT_EQ(m.replaced_controls, 0) << method;
      EXPECT_TRUE(std::isfinite(m.total_cost)) << method;
    }
  }
}

// ---------------------------------------------------------------------------
// Out-of-range options.

TEST(RiskOptions, RejectsEpsilonOutsideTheOpenUnitIntervalByName) {
  for (double eps : {0.0, 1.0, -0.5, 1.5, kNaN}) {
    RiskOptions o;
    o.epsilon = eps;
    std::string error;
    EXPECT_FALSE(o.IsValid(&error)) << eps;
    EXPECT_TRUE(Contains(error, "epsilon")) << error;
    for (const std::string& name : RiskMeasureNames()) {
      error.clear();
      EXPECT_EQ(CreateRiskMeasure(name, o, &error), nullptr)
          << name << " " << eps;
      EXPECT_TRUE(Contains(error, "epsilon")) << name << ": " << error;
    }
  }
}

TEST(RiskOptions, RejectsANegativeThetaByName) {
  RiskOptions o;
  o.theta = -0.1;
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_TRUE(Contains(error, "theta")) << error;
  EXPECT_EQ(CreateRiskMeasure("dr_cvar_bound", o, &error), nullptr);
  EXPECT_TRUE(Contains(error, "theta")) << error;
}

TEST(MpcController, ResetRejectsBadOptionsNamingTheField) {
  const Scenario s = Load("static_obstacle");
  struct Case {
    const char* field;
    void (*apply)(MpcController::Options*);
  };
  const Case cases[] = {
      {"epsilon",
       [](MpcController::Options* o) { o->risk_options.epsilon = 1.0; }},
      {"theta",
       [](MpcController::Options* o) { o->risk_options.theta = -1.0; }},
      {"horizon", [](MpcController::Options* o) { o->problem.horizon = 0; }},
      {"window", [](MpcController::Options* o) { o->window = 1; }},
      {"q_diag",
       [](MpcController::Options* o) { o->problem.q_diag[1] = -1.0; }},
      {"r_diag",
       [](MpcController::Options* o) { o->problem.r_diag[0] = -2.0; }},
      {"no_such_ut",
       [](MpcController::Options* o) { o->propagation = "no_such_ut"; }},
      {"no_such_risk",
       [](MpcController::Options* o) { o->risk = "no_such_risk"; }},
      {"no_such_solver",
       [](MpcController::Options* o) { o->solver = "no_such_solver"; }},
  };
  for (const Case& c : cases) {
    MpcController::Options o;
    c.apply(&o);
    MpcController controller(o);
    std::string error;
    EXPECT_FALSE(controller.Reset(s, &error)) << c.field;
    EXPECT_TRUE(Contains(error, c.field)) << c.field << ": " << error;
    // Compute after a failed Reset must still not produce garbage.
    Simulator sim(s, 0);
    StageReport report;
    const Input u = controller.Compute({sim.Observe()}, &report);
    EXPECT_TRUE(u.allFinite()) << c.field;
  }
}

TEST(MpcProblemOptions, RejectsAHorizonBelowOneAndNegativeWeights) {
  MpcProblemOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error)) << error;
  o.horizon = 0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_TRUE(Contains(error, "horizon")) << error;
  EXPECT_TRUE(Contains(error, "0")) << error;
  o = MpcProblemOptions();
  o.q_diag[3] = -0.2;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_TRUE(Contains(error, "q_diag")) << error;
  o = MpcProblemOptions();
  o.r_diag[1] = kNaN;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_TRUE(Contains(error, "r_diag")) << error;
}

TEST(RunOptions, RejectsNegativeCostWeights) {
  const Scenario s = Load("static_obstacle");
  for (int which = 0; which < 4; ++which) {
    RunOptions o;
    o.steps = 5;
    if (which == 0) o.q_diag[0] = -1.0;
    if (which == 1) o.r_diag[1] = -3.0;
    if (which == 2) o.q_diag[2] = kNaN;  // would make every cost NaN
    if (which == 3) o.r_diag[0] = kInf;
    std::string error;
    EXPECT_FALSE(o.IsValid(&error)) << which;
    EXPECT_TRUE(Contains(error, "q_diag")) << error;
    EXPECT_TRUE(Contains(error, "r_diag")) << error;
    PathFollower follower;
    RunMetrics m;
    EXPECT_FALSE(RunClosedLoop(s, &follower, o, &m, &error));
    EXPECT_FALSE(error.empty());
  }
}

// ---------------------------------------------------------------------------
// Unknown plugin names.

TEST(Registries, RejectUnknownNamesWithTheNameInTheError) {
  std::string error;
  EXPECT_EQ(CreatePropagator("utt", PropagatorOptions(), &error), nullptr);
  EXPECT_TRUE(Contains(error, "utt")) << error;
  error.clear();
  EXPECT_EQ(CreateRiskMeasure("cvar_wrong", RiskOptions(), &error), nullptr);
  EXPECT_TRUE(Contains(error, "cvar_wrong")) << error;
  error.clear();
  EXPECT_EQ(CreateNlpSolver("ceres_xx", NlpSolverOptions(), &error), nullptr);
  EXPECT_TRUE(Contains(error, "ceres_xx")) << error;
  MethodSpec spec;
  for (const char* bad : {"dr-ut-mpx", "ut/mean", "ut/mean/ceres_al/x",
                          "mc/mean/ceres_al", "", "///"}) {
    error.clear();
    EXPECT_FALSE(ParseMethod(bad, &spec, &error)) << bad;
    EXPECT_FALSE(error.empty()) << bad;
  }
  EXPECT_FALSE(ParseMethod("ut/mean/ceres_xx", &spec, &error));
  EXPECT_TRUE(Contains(error, "ceres_xx")) << error;
}

// ---------------------------------------------------------------------------
// Malformed, truncated or wrong-typed scenario files.

TEST(ScenarioLoader, ReportsMalformedTruncatedAndWrongTypedFilesByName) {
  const Scenario good = Load("intersection_left_turn");
  const std::string yaml = ScenarioToYaml(good);
  std::string error;
  ASSERT_TRUE(ParseScenario(yaml, "full.yaml", &error)) << error;
  // Every truncation either parses to a valid scenario or names the file.
  for (size_t cut = 0; cut < yaml.size(); cut += 3) {
    error.clear();
    std::optional<Scenario> s =
        ParseScenario(yaml.substr(0, cut), "cut.yaml", &error);
    if (s) {
      EXPECT_TRUE(s->IsValid(&error)) << cut << ": " << error;
    } else {
      EXPECT_TRUE(Contains(error, "cut.yaml")) << cut << ": " << error;
    }
  }
  // Top-level keys of a small valid file; each case replaces one.
  const std::vector<std::pair<std::string, std::string>> base = {
      {"name", "name: n\n"},
      {"ts", "ts: 0.1\n"},
      {"steps", "steps: 50\n"},
      {"safety_radius", "safety_radius: auto\n"},
      {"ego",
       "ego:\n  start: [0, 0]\n  reference:\n    route:\n"
       "      - straight: 30\n"},
      {"agents",
       "agents:\n  - name: a\n    start: [0, 10]\n"
       "    speed: 1.0\n    route:\n      - straight: 20\n"},
  };
  auto with = [&](const std::string& key, const std::string& line) {
    std::string text;
    for (const auto& [k, v] : base) text += (k == key) ? line : v;
    return text;
  };
  ASSERT_TRUE(ParseScenario(with("", ""), "base.yaml", &error)) << error;
  const std::pair<const char*, const char*> bad[] = {
      {"ts", "ts: fast\n"},
      {"steps", "steps: 1.5\n"},
      {"steps", "steps: [1, 2]\n"},
      {"ts", "ts: .nan\n"},
      {"ts", "ts: -0.1\n"},
      {"ego", "ego: 3\n"},
      {"agents", "agents: {a: 1}\n"},
      {"agents", "agents:\n  - 7\n"},
      {"safety_radius", "safety_radius: {uniform: [1]}\n"},
      {"safety_radius", "safety_radius: [1, 2, 3]\n"},
      {"ego",
       "ego:\n  start: [0]\n  reference:\n    route:\n"
       "      - straight: 30\n"},
      {"ego",
       "ego:\n  start: [0, 0]\n  reference:\n    route:\n"
       "      - straight: 30\n        arc: {radius: 1, angle_deg: 9}\n"},
  };
  for (const auto& [key, line] : bad) {
    error.clear();
    const std::string text = with(key, line);
    EXPECT_FALSE(ParseScenario(text, "bad.yaml", &error)) << text;
    EXPECT_TRUE(Contains(error, "bad.yaml")) << text << " -> " << error;
    EXPECT_TRUE(Contains(error, key)) << text << " -> " << error;
  }
  for (const char* text :
       {"\t- : :\n", "{{{{", "name: x\nname: y\n", "[1, 2]", "\xff\xfe\x00"}) {
    error.clear();
    EXPECT_FALSE(ParseScenario(text, "junk.yaml", &error)) << text;
    EXPECT_TRUE(Contains(error, "junk.yaml")) << text << " -> " << error;
  }
}

TEST(ScenarioLoader, RejectsNonFiniteNumbersInAnOtherwiseValidFile) {
  const std::string yaml = ScenarioToYaml(Load("static_obstacle"));
  // A time step, a start coordinate or a segment length of .nan or .inf is
  // rejected by key.
  std::string error;
  for (const char* value : {".nan", ".inf", "-.inf"}) {
    std::string text = "name: n\nts: " + std::string(value) +
                       "\nego:\n  start: [0, 0]\n  reference:\n    route:\n"
                       "      - straight: 10\n";
    error.clear();
    EXPECT_FALSE(ParseScenario(text, "nan.yaml", &error)) << value;
    EXPECT_TRUE(Contains(error, "ts")) << error;
    text = "name: n\nego:\n  start: [0, " + std::string(value) +
           "]\n  reference:\n    route:\n      - straight: 10\n";
    error.clear();
    EXPECT_FALSE(ParseScenario(text, "nan.yaml", &error)) << value;
    EXPECT_TRUE(Contains(error, "start")) << error;
    text =
        "name: n\nego:\n  start: [0, 0]\n  reference:\n    route:\n"
        "      - straight: " +
        std::string(value) + "\n";
    error.clear();
    EXPECT_FALSE(ParseScenario(text, "nan.yaml", &error)) << value;
    EXPECT_TRUE(Contains(error, "straight")) << error;
  }
  EXPECT_TRUE(ParseScenario(yaml, "ok.yaml", &error)) << error;
}

// ---------------------------------------------------------------------------
// Duplicate GP inputs and constant targets.

TEST(GaussianProcess,
     FitsDuplicateInputsAndConstantTargetsWithFinitePredictions) {
  const int m = 40;
  Matrix X(m, 3), Y(m, 2);
  for (int i = 0; i < m; ++i) {
    X.row(i) << 1.0, -2.0, 0.5;  // every input the same
    Y.row(i) << 3.0, 3.0;        // constant targets
  }
  GaussianProcess gp;
  GpFitReport report;
  // A tiny noise makes K = sf2 11^T + sn2 I as close to singular as allowed.
  GpHyperparameters h = GpHyperparameters::Default(3);
  h.noise_variance = 1e-12;
  ASSERT_TRUE(gp.Fit(X, Y, {h}, &report)) << report.message;
  EXPECT_EQ(report.num_duplicate_inputs, m - 1);
  const double x[3] = {1.0, -2.0, 0.5};
  double mean[2], var[2], dmean[6], dvar[6];
  ASSERT_TRUE(gp.Predict(x, mean, var, dmean, dvar));
  EXPECT_NEAR(mean[0], 3.0, 1e-6);
  EXPECT_NEAR(mean[1], 3.0, 1e-6);
  for (double v : var) {
    EXPECT_TRUE(std::isfinite(v));
    EXPECT_GE(v, 0.0);
  }
  for (double d : dmean) EXPECT_TRUE(std::isfinite(d));
  for (double d : dvar) EXPECT_TRUE(std::isfinite(d));
  // Sliding the same point in keeps the fit usable.
  const double y[2] = {3.0, 3.0};
  EXPECT_TRUE(gp.Slide(x, y, &report)) << report.message;
  ASSERT_TRUE(gp.Predict(x, mean, var, nullptr, nullptr));
  EXPECT_TRUE(std::isfinite(mean[0]) && std::isfinite(var[0]));
}

TEST(GaussianProcess, RejectsNonFiniteOrTooFewDataWithAMessage) {
  Matrix X = Matrix::Random(10, 2), Y = Matrix::Random(10, 1);
  GaussianProcess gp;
  GpFitReport report;
  X(3, 1) = kNaN;
  EXPECT_FALSE(gp.Fit(X, Y, {GpHyperparameters::Default(2)}, &report));
  EXPECT_FALSE(report.message.empty());
  EXPECT_FALSE(gp.Fit(X.topRows(1), Y.topRows(1),
                      {GpHyperparameters::Default(2)}, &report));
  EXPECT_FALSE(report.message.empty());
  EXPECT_FALSE(gp.fitted());
}

// Closed loop where the obstacle stands still: the obstacle GP windows are
// all one input with zero increments.
TEST(MpcController, LearnsFromAStandingObstacleWithoutNaN) {
  Scenario s = Load("static_obstacle");
  s.observation_noise_std = 0.0;
  CorruptingController wrapped(MakeFastController("dr-ut-mpc"), -1, -1,
                               [](Observation*) {});
  RunOptions options;
  options.steps = 30;
  RunMetrics m;
  std::string error;
  ASSERT_TRUE(RunClosedLoop(s, &wrapped, options, &m, &error)) << error;
  EXPECT_TRUE(AllFinite(wrapped.controls()));
  EXPECT_EQ(m.replaced_controls, 0);
  EXPECT_FALSE(m.collided);
}

// ---------------------------------------------------------------------------
// A covariance that is not positive definite.

TEST(LowerSquareRoot, RepairsAnIndefiniteCovarianceIntoAFiniteFactor) {
  Eigen::MatrixXd cov(3, 3);
  cov << 1.0, 2.0, 0.0,  //
      2.0, 1.0, 0.0,     // eigenvalues 3 and -1
      0.0, 0.0, -4.0;
  Eigen::MatrixXd L;
  int repaired = 0;
  std::string error;
  ASSERT_TRUE(LowerSquareRoot(cov, &L, &repaired, &error)) << error;
  EXPECT_TRUE(L.allFinite());
  EXPECT_GE(repaired, 1);
  // L L^T is a valid (positive semi-definite) covariance.
  const Eigen::MatrixXd P = L * L.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(P);
  EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-12);
  cov(0, 0) = kNaN;
  EXPECT_FALSE(LowerSquareRoot(cov, &L, &repaired, &error));
  EXPECT_TRUE(Contains(error, "not finite")) << error;
}

TEST(UnscentedTransform, GivesFiniteSigmaPointsForAnIndefiniteCovariance) {
  UnscentedTransform ut;
  std::string error;
  ASSERT_TRUE(UnscentedTransform::Create(2, UnscentedTransform::Options(), &ut,
                                         &error));
  Eigen::Matrix2d cov;
  cov << -1.0, 0.0, 0.0, 2.0;
  Eigen::MatrixXd points;
  ASSERT_TRUE(ut.SigmaPoints(Eigen::Vector2d(1.0, 2.0), cov, &points, &error))
      << error;
  EXPECT_TRUE(points.allFinite());
  cov(1, 1) = kInf;
  EXPECT_FALSE(ut.SigmaPoints(Eigen::Vector2d(1.0, 2.0), cov, &points, &error));
  EXPECT_FALSE(error.empty());
}

TEST(Propagator, HandlesAnIndefiniteObstacleCovarianceInTheForecast) {
  KinematicBicycleModel nominal;
  SafetyLoss loss(5.0);
  const int K = 10;
  for (const std::string& name : PropagatorNames()) {
    std::string error;
    std::unique_ptr<Propagator> p =
        CreatePropagator(name, PropagatorOptions(), &error);
    ASSERT_TRUE(p) << error;
    PropagationProblem problem;
    problem.nominal = &nominal;
    problem.loss = &loss;
    problem.x0 = EgoState(0, 0, 0, 5);
    problem.horizon = K;
    ObstacleForecast f;
    for (int k = 0; k <= K; ++k) {
      f.means.push_back(ObstacleState(20.0, 0.5, M_PI, 2.0));
      StateMatrix c = StateMatrix::Identity() * 0.1 * k;
      c(0, 1) = c(1, 0) = 0.5 * k;  // |offdiag| > diag: indefinite
      c(3, 3) = -0.2 * k;           // a negative variance
      f.covariances.push_back(c);
    }
    problem.obstacles.push_back(f);
    Eigen::MatrixX2d U = Eigen::MatrixX2d::Zero(K, 2);
    Propagation out;
    const bool ok = p->Propagate(problem, U, true, &out, &error);
    if (!ok) {
      EXPECT_FALSE(error.empty()) << name;
      continue;
    }
    for (const StagePrediction& s : out.stages) {
      EXPECT_TRUE(s.mean.allFinite()) << name;
      for (const LossSamples& l : s.losses) {
        EXPECT_TRUE(l.values.allFinite()) << name;
      }
      for (const RowMatrix& j : s.loss_jacobians)
        EXPECT_TRUE(j.allFinite()) << name;
    }
    // A non-finite covariance is an error, never NaN losses.
    problem.obstacles[0].covariances[3](2, 2) = kNaN;
    error.clear();
    if (p->Propagate(problem, U, true, &out, &error)) {
      for (const StagePrediction& s : out.stages) {
        for (const LossSamples& l : s.losses) {
          EXPECT_TRUE(l.values.allFinite())
              << name << " accepted a NaN covariance";
        }
      }
    } else {
      EXPECT_FALSE(error.empty()) << name;
    }
  }
}

// ---------------------------------------------------------------------------
// A solver that diverges or hits its cap.

// min 1/2 ((1 - x)^2 + (10 (y - x^2))^2) s.t. x^2 + y^2 <= 1.
class DiskRosenbrock final : public NlpProblem {
 public:
  explicit DiskRosenbrock(bool nan_everywhere = false, double nan_beyond = kInf)
      : nan_everywhere_(nan_everywhere), nan_beyond_(nan_beyond) {}
  int NumVariables() const override { return 2; }
  int NumResiduals() const override { return 2; }
  int NumConstraints() const override { return 1; }
  void Bounds(double* lower, double* upper) const override {
    lower[0] = lower[1] = -5.0;
    upper[0] = upper[1] = 5.0;
  }
  bool Evaluate(const double* z, double* r, double* J, double* c,
                double* Jc) const override {
    const double x = z[0], y = z[1];
    const bool poison = nan_everywhere_ || std::abs(x) > nan_beyond_;
    const double v = poison ? kNaN : 0.0;
    if (r) {
      r[0] = 1.0 - x + v;
      r[1] = 10.0 * (y - x * x) + v;
    }
    if (J) {
      J[0] = -1.0;
      J[1] = 0.0;
      J[2] = -20.0 * x + v;
      J[3] = 10.0;
    }
    if (c) c[0] = x * x + y * y - 1.0 + v;
    if (Jc) {
      Jc[0] = 2.0 * x + v;
      Jc[1] = 2.0 * y;
    }
    return true;  // returns NaN values rather than failing honestly
  }

 private:
  bool nan_everywhere_;
  double nan_beyond_;
};

TEST(NlpSolver, StopsAtAnIterationCapOfOneWithAFinitePoint) {
  NlpSolverOptions o;
  o.max_iterations = 1;
  for (const std::string& name : NlpSolverNames()) {
    std::string error;
    std::unique_ptr<NlpSolver> solver = CreateNlpSolver(name, o, &error);
    ASSERT_TRUE(solver) << error;
    DiskRosenbrock problem;
    double z[2] = {-1.2, 1.0};
    SolverWarmStart warm;
    const SolverSummary s = solver->Solve(problem, z, &warm);
    EXPECT_NE(s.termination, SolverTermination::kConverged) << name;
    EXPECT_TRUE(std::isfinite(z[0]) && std::isfinite(z[1])) << name;
    EXPECT_LE(s.iterations, 2) << name << ": " << s.BriefReport();
    EXPECT_FALSE(s.BriefReport().empty());
  }
}

TEST(NlpSolver, ReportsAProblemReturningNaNAsAFailureWithAFinitePoint) {
  for (const std::string& name : NlpSolverNames()) {
    std::string error;
    std::unique_ptr<NlpSolver> solver =
        CreateNlpSolver(name, NlpSolverOptions(), &error);
    ASSERT_TRUE(solver) << error;
    DiskRosenbrock problem(/*nan_everywhere=*/true);
    double z[2] = {0.3, 0.2};
    const SolverSummary s = solver->Solve(problem, z, nullptr);
    EXPECT_FALSE(s.IsUsable(1e-4)) << name << ": " << s.BriefReport();
    EXPECT_TRUE(std::isfinite(z[0]) && std::isfinite(z[1])) << name;
  }
}

TEST(NlpSolver, KeepsAFinitePointWhenTheProblemTurnsNaNAlongTheWay) {
  for (const std::string& name : NlpSolverNames()) {
    std::string error;
    std::unique_ptr<NlpSolver> solver =
        CreateNlpSolver(name, NlpSolverOptions(), &error);
    ASSERT_TRUE(solver) << error;
    // NaN beyond |x| = 1.1: the start is clean, some trial steps are not.
    DiskRosenbrock problem(false, 1.1);
    double z[2] = {-1.0, 0.0};
    const SolverSummary s = solver->Solve(problem, z, nullptr);
    EXPECT_TRUE(std::isfinite(z[0]) && std::isfinite(z[1])) << name;
    EXPECT_TRUE(std::isfinite(s.max_violation))
        << name << ": " << s.BriefReport();
  }
}

TEST(RunClosedLoop, CountsFallbacksWhenTheSolverIsCappedAtOneIteration) {
  const Scenario s = Load("static_obstacle");
  MpcController::Options o;  // dr-ut-mpc
  o.solver_options.max_iterations = 1;
  o.window = 20;
  auto inner = std::make_unique<MpcController>(o);
  CorruptingController c(std::move(inner), -1, -1, [](Observation*) {});
  RunOptions options;
  options.steps = 60;
  RunMetrics m;
  std::string error;
  ASSERT_TRUE(RunClosedLoop(s, &c, options, &m, &error)) << error;
  EXPECT_TRUE(AllFinite(c.controls()));
  EXPECT_EQ(m.replaced_controls, 0);
  EXPECT_EQ(m.steps, 60);
  EXPECT_TRUE(std::isfinite(m.total_cost));
}

// ---------------------------------------------------------------------------
// An infeasible instance.

TEST(RunClosedLoop, RecordsTheFallbackWhenTheObstacleSitsOnTheEgo) {
  Scenario s = Load("static_obstacle");
  s.agents[0].start_offset = RandomValue::Fixed(0.0);
  s.agents[0].route.start = Point2(1.75, 1.0);
  for (const char* method : {"vanilla-mpc", "dr-ut-mpc"}) {
    CorruptingController c(MakeController(method), -1, -1, [](Observation*) {});
    RunOptions options;
    options.steps = 20;
    RunMetrics m;
    std::string error;
    ASSERT_TRUE(RunClosedLoop(s, &c, options, &m, &error))
        << method << ": " << error;
    EXPECT_TRUE(AllFinite(c.controls())) << method;
    EXPECT_EQ(m.replaced_controls, 0) << method;
    EXPECT_GE(m.fallback_stages, 1) << method;
    EXPECT_GE(m.infeasible_stages, 1) << method;
    EXPECT_TRUE(m.collided) << method;  // it starts in collision
  }
}

}  // namespace
}  // namespace riskmpc
