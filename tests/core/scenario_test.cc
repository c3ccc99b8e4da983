#include "riskmpc/core/scenario.h"

#include <gtest/gtest.h>

#include "riskmpc/core/closed_loop.h"
#include "riskmpc/core/path_follower.h"
#include "riskmpc/core/simulator.h"

namespace riskmpc {
namespace {

TEST(Scenario, ShipsTheFourScenariosOfTheLibrary) {
  const auto names = ShippedScenarioNames();
  for (const char* n : {"crossing_pedestrian", "highway_cut_in",
                        "intersection_left_turn", "static_obstacle"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
    std::string error;
    EXPECT_TRUE(LoadScenario(n, &error).has_value()) << error;
  }
}

TEST(Scenario, IntersectionHasThePapersSettings) {
  std::string error;
  auto s = LoadScenario("intersection_left_turn", &error);
  ASSERT_TRUE(s) << error;
  EXPECT_DOUBLE_EQ(s->ts, 0.1);
  EXPECT_EQ(s->steps, 400);
  EXPECT_DOUBLE_EQ(s->ego.waypoint_spacing, 0.5);
  EXPECT_DOUBLE_EQ(s->ego.reference_speed, 5.0);
  ASSERT_EQ(s->agents.size(), 1u);
  // r = sum of both cars' half-diagonals, about 5 m.
  EXPECT_NEAR(s->SafetyRadius(), 5.04, 0.01);
}

TEST(Scenario, RoundTripsThroughYaml) {
  for (const std::string& name : ShippedScenarioNames()) {
    std::string error;
    auto a = LoadScenario(name, &error);
    ASSERT_TRUE(a) << error;
    const std::string text = ScenarioToYaml(*a);
    auto b = ParseScenario(text, "roundtrip", &error);
    ASSERT_TRUE(b) << error << "\n" << text;
    EXPECT_EQ(text, ScenarioToYaml(*b)) << name;
    // The same seed gives the same agent routes from both.
    Simulator sa(*a, 5), sb(*b, 5);
    for (int t = 0; t < 50; ++t) {
      sa.Step(Input(0.1, 0.0));
      sb.Step(Input(0.1, 0.0));
    }
    for (size_t i = 0; i < sa.agents().size(); ++i) {
      EXPECT_EQ(sa.agents()[i].state(), sb.agents()[i].state());
    }
  }
}

std::string Minimal(const std::string& extra_agent_line = "") {
  return "name: t\n"
         "ego:\n"
         "  start: [0, 0]\n"
         "  reference:\n"
         "    route:\n"
         "      - straight: 50\n"
         "agents:\n"
         "  - name: a\n"
         "    start: [0, 10]\n"
         "    speed: 1.0\n" +
         extra_agent_line +
         "    route:\n"
         "      - straight: 20\n";
}

TEST(Scenario, AcceptsAMinimalFile) {
  std::string error;
  EXPECT_TRUE(ParseScenario(Minimal(), "min.yaml", &error)) << error;
}

TEST(Scenario, UnknownKeyIsReportedWithFileKeyAndLine) {
  std::string error;
  EXPECT_FALSE(ParseScenario(Minimal("    colour: red\n"), "bad.yaml", &error));
  EXPECT_NE(error.find("bad.yaml:11"), std::string::npos) << error;
  EXPECT_NE(error.find("agents[0].colour"), std::string::npos) << error;
}

TEST(Scenario, WrongTypeIsReportedWithKeyAndLine) {
  std::string error;
  EXPECT_FALSE(ParseScenario(Minimal("    width: wide\n"), "bad.yaml", &error));
  EXPECT_NE(error.find("bad.yaml:11"), std::string::npos) << error;
  EXPECT_NE(error.find("agents[0].width"), std::string::npos) << error;
}

TEST(Scenario, BadValuesAreRejectedByName) {
  std::string error;
  EXPECT_FALSE(ParseScenario(Minimal("    length: -2\n"), "f", &error));
  EXPECT_NE(error.find("agents[0].length"), std::string::npos) << error;
  EXPECT_FALSE(ParseScenario(Minimal("    start_time: {uniform: [3, 1]}\n"),
                             "f", &error));
  EXPECT_NE(error.find("high is below low"), std::string::npos) << error;
  EXPECT_FALSE(ParseScenario(Minimal("    kind: bicycle\n"), "f", &error));
  EXPECT_NE(error.find("kind"), std::string::npos) << error;
}

TEST(Scenario, TruncatedAndEmptyFilesGiveErrorsNotCrashes) {
  const std::string full = Minimal();
  std::string error;
  for (size_t cut = 0; cut < full.size(); cut += 7) {
    error.clear();
    auto s = ParseScenario(full.substr(0, cut), "cut.yaml", &error);
    if (!s) {
      EXPECT_NE(error.find("cut.yaml"), std::string::npos) << cut;
    }
  }
  EXPECT_FALSE(ParseScenario("", "empty.yaml", &error));
  EXPECT_NE(error.find("empty.yaml"), std::string::npos);
  EXPECT_FALSE(ParseScenario("ego: [unclosed", "broken.yaml", &error));
  EXPECT_NE(error.find("broken.yaml:"), std::string::npos) << error;
}

TEST(Scenario, UnknownNameAndMissingFileAreReported) {
  std::string error;
  EXPECT_FALSE(LoadScenario("no_such_scenario", &error));
  EXPECT_NE(error.find("no_such_scenario"), std::string::npos);
  EXPECT_FALSE(LoadScenario("/nonexistent/x.yaml", &error));
  EXPECT_NE(error.find("/nonexistent/x.yaml"), std::string::npos);
}

TEST(Simulator, SameSeedGivesTheSameRunBitForBit) {
  std::string error;
  auto s = LoadScenario("intersection_left_turn", &error);
  ASSERT_TRUE(s) << error;
  Simulator a(*s, 11), b(*s, 11), c(*s, 12);
  bool differs = false;
  for (int t = 0; t < 200; ++t) {
    const Input u(0.2 * std::sin(0.1 * t), 0.01 * std::cos(0.05 * t));
    a.Step(u);
    b.Step(u);
    c.Step(u);
    ASSERT_EQ(a.Observe().ego, b.Observe().ego);
    ASSERT_EQ(a.Observe().obstacles[0], b.Observe().obstacles[0]);
    differs |= a.Observe().obstacles[0] != c.Observe().obstacles[0];
  }
  EXPECT_TRUE(differs) << "another seed must give another obstacle run";
}

TEST(Simulator, LeadCarOfTheIntersectionTurnsLeft) {
  std::string error;
  auto s = LoadScenario("intersection_left_turn", &error);
  ASSERT_TRUE(s) << error;
  for (uint64_t seed = 0; seed < 5; ++seed) {
    Simulator sim(*s, seed);
    for (int t = 0; t < 400; ++t) sim.Step(Input::Zero());
    const ObstacleState o = sim.agents()[0].state();
    EXPECT_NEAR(WrapAngle(o[kPhi]), M_PI, 1e-6) << seed;  // heading west
    EXPECT_LT(o[kX], -10.0) << seed;
  }
}

TEST(ClosedLoop, PathFollowerTracksAnEmptyRoadWithoutViolations) {
  std::string error;
  auto s = ParseScenario(
      "name: empty\nsteps: 200\nego:\n  start: [0.5, 0]\n  heading_deg: 90\n"
      "  speed: 3.0\n  reference:\n    route:\n      - straight: 40\n"
      "      - arc: {radius: 30, angle_deg: 45}\n      - straight: 100\n"
      "road:\n  lateral_limits: [-1.0, 1.0]\n",
      "empty", &error);
  ASSERT_TRUE(s) << error;
  PathFollower follower;
  RunOptions options;
  RunMetrics m;
  ASSERT_TRUE(RunClosedLoop(*s, &follower, options, &m, &error)) << error;
  EXPECT_EQ(m.steps, 200);
  EXPECT_FALSE(m.collided);
  EXPECT_EQ(m.lane_violation_steps, 0);
  EXPECT_EQ(m.fallback_stages, 0);
  EXPECT_NEAR(m.progress, 5.0 * 20.0, 8.0);  // about 5 m/s for 20 s
}

class NanController final : public Controller {
 public:
  std::string name() const override { return "nan"; }
  bool Reset(const Scenario&, std::string*) override { return true; }
  Input Compute(const std::vector<Observation>&, StageReport*) override {
    return Input(NAN, 5.0);
  }
};

TEST(ClosedLoop, NeverAppliesANonFiniteControlAndCountsTheReplacement) {
  std::string error;
  auto s = LoadScenario("static_obstacle", &error);
  ASSERT_TRUE(s) << error;
  NanController c;
  RunOptions options;
  options.steps = 30;
  RunMetrics m;
  ASSERT_TRUE(RunClosedLoop(*s, &c, options, &m, &error)) << error;
  EXPECT_EQ(m.replaced_controls, 30);
  EXPECT_EQ(m.fallback_stages, 30);
  EXPECT_TRUE(std::isfinite(m.total_cost));
}

}  // namespace
}  // namespace riskmpc
