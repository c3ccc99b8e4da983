#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "ablation_runner.h"
#include "riskmpc/core/path_follower.h"
#include "riskmpc/core/scenario.h"
#include "riskmpc/solvers/mpc_controller.h"
#include "riskmpc/solvers/nlp_solver.h"

namespace riskmpc {
namespace {

// Short closed loops of the path follower: the runner's behaviour does not
// depend on the controller, and these take milliseconds.
const std::vector<std::string> kShort = {"--methods=path-follower", "--seeds=4",
                                         "--steps=30", "--quiet"};

std::vector<std::string> With(std::vector<std::string> base,
                              const std::vector<std::string>& extra) {
  base.insert(base.end(), extra.begin(), extra.end());
  return base;
}

struct Result {
  int code = -1;
  std::string out;
  std::string err;
};

Result RunMain(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  Result r;
  r.code = AblationMain(args, out, err);
  r.out = out.str();
  r.err = err.str();
  return r;
}

std::filesystem::path TempDir() {
  // One directory per process: ctest -j and other checkouts run this binary
  // at the same time.
  return std::filesystem::temp_directory_path() /
         ("riskmpc_ablation_test_" + std::to_string(getpid()));
}

std::string TempPath(const std::string& name) {
  std::filesystem::create_directories(TempDir());
  return (TempDir() / name).string();
}

class RemoveTempDir final : public testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(TempDir(), ec);
  }
};
testing::Environment* const kRemoveTempDir =
    testing::AddGlobalTestEnvironment(new RemoveTempDir);

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A record with given cost/collision and per-stage times.
RunRecord MakeRecord(const std::string& method, uint64_t seed, double cost,
                     bool collided, std::vector<double> times) {
  RunRecord r;
  r.method = method;
  r.seed = seed;
  r.ok = true;
  r.metrics.seed = seed;
  r.metrics.total_cost = cost;
  r.metrics.collided = collided;
  r.metrics.stage_time_ms = std::move(times);
  r.metrics.max_safety_loss = -cost / 10.0;
  r.metrics.min_distance = cost / 100.0;
  r.metrics.fallback_stages = 1;
  r.metrics.infeasible_stages = 2;
  r.metrics.max_violation = cost * 1e-3;
  return r;
}

TEST(ParseAblationFlags, HasThePaperExperimentAsDefaults) {
  AblationOptions o;
  std::string error;
  ASSERT_TRUE(ParseAblationFlags({}, &o, &error)) << error;
  EXPECT_EQ(o.scenario, "intersection_left_turn");
  EXPECT_EQ(o.methods, (std::vector<std::string>{"vanilla-mpc", "mean-mpc",
                                                 "cvar-mpc", "dr-ut-mpc"}));
  EXPECT_EQ(o.seeds, 20);
  EXPECT_EQ(o.first_seed, 0u);
  EXPECT_EQ(o.jobs, 1);
  EXPECT_EQ(o.steps, -1);
  EXPECT_EQ(o.format, AblationFormat::kMarkdown);
  EXPECT_TRUE(o.output.empty());
  EXPECT_FALSE(o.sharded());
  EXPECT_FALSE(o.merging());
  EXPECT_TRUE(o.timing);
  EXPECT_EQ(o.method_settings.min_lengthscale, 0.0);
  // The risk measures' parameters of the presets.
  EXPECT_EQ(o.method_settings.epsilon, 0.95);
  EXPECT_EQ(o.method_settings.epsilon, MethodSettings().epsilon);
  EXPECT_EQ(o.method_settings.theta, 0.1);
  EXPECT_EQ(o.method_settings.theta, MethodSettings().theta);
  // Ceres as the presets configure it.
  EXPECT_TRUE(o.method_settings.ceres.line_search);
  EXPECT_EQ(o.method_settings.ceres.line_search_interpolation, "cubic");
  EXPECT_EQ(o.method_settings.ceres.trust_region, "levenberg_marquardt");
  EXPECT_EQ(o.method_settings.ceres.linear_solver, "dense_qr");
  NlpSolverOptions solver_defaults, from_flags;
  o.method_settings.ceres.ApplyTo(&from_flags);
  EXPECT_EQ(from_flags.trust_region, solver_defaults.trust_region);
  EXPECT_EQ(from_flags.linear_solver, solver_defaults.linear_solver);
  EXPECT_EQ(from_flags.ceres_line_search_interpolation,
            solver_defaults.ceres_line_search_interpolation);
  // sqp's QP solver as the presets and the solver options choose it.
  EXPECT_EQ(o.method_settings.sqp_qp_solver, "dual_active_set");
  EXPECT_EQ(o.method_settings.sqp_qp_solver, solver_defaults.sqp_qp_solver);
  EXPECT_EQ(o.method_settings.sqp_qp_solver, MethodSettings().sqp_qp_solver);
  // The multipliers at their own index, as the presets carry them.
  EXPECT_FALSE(o.method_settings.shift_multipliers);
  EXPECT_EQ(o.method_settings.shift_multipliers,
            MethodSettings().shift_multipliers);
  EXPECT_EQ(o.method_settings.shift_multipliers,
            MpcController::Options().shift_multipliers);
  // Each hyperparameter fit within its stage.
  EXPECT_EQ(o.method_settings.fit_delay, 0);
  EXPECT_EQ(o.method_settings.fit_delay, MethodSettings().fit_delay);
  EXPECT_EQ(o.method_settings.fit_delay, MpcController::Options().fit_delay);
  // One fit, as the paper's.
  EXPECT_EQ(o.method_settings.refit_every, 0);
  EXPECT_EQ(o.method_settings.refit_every, MethodSettings().refit_every);
  EXPECT_EQ(o.method_settings.refit_every,
            MpcController::Options().refit_every);
  EXPECT_EQ(o.method_settings.refit_models, "all");
  EXPECT_EQ(o.method_settings.refit_models,
            MpcController::Options().refit_models);
  // The paper's features: the ego residual over all six inputs, the
  // obstacles over [x, y, v].
  EXPECT_EQ(o.method_settings.ego_features, "identity");
  EXPECT_EQ(o.method_settings.ego_features,
            GpResidualModel::Options().feature_map);
  EXPECT_EQ(o.method_settings.obstacle_features, "obstacle_xyv");
  EXPECT_EQ(o.method_settings.obstacle_features,
            GpTransitionModel::Options().feature_map);
}

TEST(ParseAblationFlags, ReadsEveryFlagInBothForms) {
  AblationOptions o;
  std::string error;
  ASSERT_TRUE(ParseAblationFlags({"--scenario=highway_cut_in",
                                  "--methods=a, b/c/d ,e",
                                  "--seeds",
                                  "7",
                                  "--first_seed=100",
                                  "--jobs=3",
                                  "--steps=50",
                                  "--format=csv",
                                  "--output=x.csv",
                                  "--trajectories",
                                  "dir",
                                  "--shard=1/4",
                                  "--no_timing",
                                  "--stop_on_collision",
                                  "--quiet",
                                  "--min_lengthscale",
                                  "0.5",
                                  "--no_ceres_line_search",
                                  "--ceres_line_search_interpolation",
                                  "bisection",
                                  "--ceres_trust_region=dogleg",
                                  "--ceres_linear_solver",
                                  "dense_normal_cholesky",
                                  "--sqp_qp_solver=interior_point",
                                  "--shift_multipliers",
                                  "--fit_delay",
                                  "4",
                                  "--refit_every=30",
                                  "--refit_models",
                                  "obstacles",
                                  "--ego_features=ego_heading_trig",
                                  "--obstacle_features",
                                  "obstacle_heading_trig"},
                                 &o, &error))
      << error;
  EXPECT_EQ(o.scenario, "highway_cut_in");
  EXPECT_EQ(o.methods, (std::vector<std::string>{"a", "b/c/d", "e"}));
  EXPECT_EQ(o.seeds, 7);
  EXPECT_EQ(o.first_seed, 100u);
  EXPECT_EQ(o.jobs, 3);
  EXPECT_EQ(o.steps, 50);
  EXPECT_EQ(o.format, AblationFormat::kCsv);
  EXPECT_EQ(o.output, "x.csv");
  EXPECT_EQ(o.trajectories, "dir");
  EXPECT_EQ(o.shard_index, 1);
  EXPECT_EQ(o.shard_count, 4);
  EXPECT_FALSE(o.timing);
  EXPECT_TRUE(o.stop_on_collision);
  EXPECT_TRUE(o.quiet);
  EXPECT_EQ(o.method_settings.min_lengthscale, 0.5);
  EXPECT_FALSE(o.method_settings.ceres.line_search);
  EXPECT_EQ(o.method_settings.ceres.line_search_interpolation, "bisection");
  EXPECT_EQ(o.method_settings.ceres.trust_region, "dogleg");
  EXPECT_EQ(o.method_settings.ceres.linear_solver, "dense_normal_cholesky");
  EXPECT_EQ(o.method_settings.sqp_qp_solver, "interior_point");
  EXPECT_TRUE(o.method_settings.shift_multipliers);
  EXPECT_EQ(o.method_settings.fit_delay, 4);
  EXPECT_EQ(o.method_settings.refit_every, 30);
  EXPECT_EQ(o.method_settings.refit_models, "obstacles");
  EXPECT_EQ(o.method_settings.ego_features, "ego_heading_trig");
  EXPECT_EQ(o.method_settings.obstacle_features, "obstacle_heading_trig");
}

TEST(ParseAblationFlags, ReadsTheRiskParameters) {
  AblationOptions o;
  std::string error;
  ASSERT_TRUE(ParseAblationFlags({"--epsilon=0.9", "--theta", "2"}, &o, &error))
      << error;
  EXPECT_EQ(o.method_settings.epsilon, 0.9);
  EXPECT_EQ(o.method_settings.theta, 2.0);
  ASSERT_TRUE(ParseAblationFlags({"--theta=0"}, &o, &error)) << error;
  EXPECT_EQ(o.method_settings.theta, 0.0);  // the measures' nominal case
}

TEST(ParseAblationFlags, AcceptsEveryQpSolverOfSqp) {
  for (const char* qp :
       {"dual_active_set", "dual_active_set_cold", "interior_point"}) {
    AblationOptions o;
    std::string error;
    ASSERT_TRUE(
        ParseAblationFlags({std::string("--sqp_qp_solver=") + qp}, &o, &error))
        << qp << ": " << error;
    EXPECT_EQ(o.method_settings.sqp_qp_solver, qp);
  }
}

TEST(ParseAblationFlags, MergeTakesEveryFollowingFile) {
  AblationOptions o;
  std::string error;
  // A flag ends the file list; later positional arguments are an error.
  EXPECT_FALSE(ParseAblationFlags(
      {"--merge", "a.json", "--format=json", "c.json"}, &o, &error));
  ASSERT_TRUE(ParseAblationFlags(
      {"--format=json", "--merge", "a.json", "b.json"}, &o, &error))
      << error;
  EXPECT_EQ(o.merge_files, (std::vector<std::string>{"a.json", "b.json"}));
  EXPECT_TRUE(o.merging());
}

TEST(ParseAblationFlags, RejectsBadInputWithAMessageNamingTheFlag) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--seeds=0"}, "--seeds"},
      {{"--seeds=-3"}, "--seeds"},
      {{"--seeds=2x"}, "--seeds"},
      {{"--jobs=x"}, "--jobs"},
      {{"--jobs=0"}, "--jobs"},
      {{"--steps=0"}, "--steps"},
      {{"--first_seed=-1"}, "--first_seed"},
      {{"--shard=3/2"}, "--shard"},
      {{"--shard=1"}, "--shard"},
      {{"--shard=a/b"}, "--shard"},
      {{"--shard=0/0"}, "--shard"},
      {{"--format=xml"}, "--format"},
      {{"--min_lengthscale=-1"}, "--min_lengthscale"},
      {{"--min_lengthscale=abc"}, "--min_lengthscale"},
      {{"--min_lengthscale=nan"}, "--min_lengthscale"},
      {{"--min_lengthscale=1e999"}, "--min_lengthscale"},
      {{"--min_lengthscale="}, "--min_lengthscale"},
      {{"--epsilon=0"}, "--epsilon"},
      {{"--epsilon=1"}, "--epsilon"},
      {{"--epsilon=nan"}, "--epsilon"},
      {{"--epsilon=high"}, "--epsilon"},
      {{"--theta=-0.1"}, "--theta"},
      {{"--theta=inf"}, "--theta"},
      {{"--theta="}, "--theta"},
      {{"--ceres_line_search_interpolation=wolfe"},
       "--ceres_line_search_interpolation"},
      {{"--ceres_line_search_interpolation"},
       "--ceres_line_search_interpolation"},
      {{"--ceres_trust_region=newton"}, "--ceres_trust_region"},
      {{"--ceres_trust_region="}, "--ceres_trust_region"},
      {{"--ceres_linear_solver=sparse_schur"}, "--ceres_linear_solver"},
      {{"--ceres_linear_solver"}, "--ceres_linear_solver"},
      {{"--sqp_qp_solver=simplex"}, "--sqp_qp_solver"},
      {{"--sqp_qp_solver="}, "--sqp_qp_solver"},
      {{"--refit_every=10", "--refit_models=obstacle"}, "--refit_models"},
      {{"--refit_models="}, "--refit_models"},
      {{"--ego_features=pca"}, "--ego_features"},
      // Maps that take the other model's inputs.
      {{"--ego_features=obstacle_xyv"}, "--ego_features"},
      {{"--obstacle_features=ego_position_free"}, "--obstacle_features"},
      {{"--obstacle_features"}, "--obstacle_features"},
      {{"--methods=a,,b"}, "--methods"},
      {{"--methods=a,a"}, "--methods"},
      {{"--frobnicate=1"}, "--frobnicate"},
      {{"--list=yes"}, "--list"},
      {{"--seeds"}, "--seeds"},
      {{"stray"}, "stray"},
      {{"--merge"}, "--merge"},
      {{"--shard=0/2", "--merge", "a.json"}, "--merge"},
  };
  for (const auto& [args, flag] : cases) {
    AblationOptions o;
    std::string error;
    EXPECT_FALSE(ParseAblationFlags(args, &o, &error)) << args[0];
    EXPECT_NE(error.find(flag), std::string::npos)
        << "'" << error << "' does not name " << flag;
  }
}

TEST(AblationMain, ExitsWithCodeTwoOnBadFlagsAndUnknownNames) {
  for (const std::vector<std::string>& args :
       std::vector<std::vector<std::string>>{
           {"--seeds=0"},
           {"--jobs=x"},
           {"--shard=3/2"},
           {"--format=xml"},
           {"--bogus"},
           {"--methods=no-such-method", "--steps=5", "--seeds=1"},
           {"--methods=path-follower", "--scenario=no_such_scenario"},
           {"--methods=path-follower", "--scenario=/nonexistent/file.yaml"},
           {"--merge", "/nonexistent/shard.json"}}) {
    const Result r = RunMain(args);
    EXPECT_EQ(r.code, 2) << args[0];
    EXPECT_TRUE(r.out.empty()) << args[0];
    EXPECT_FALSE(r.err.empty()) << args[0];
  }
  const Result unknown = RunMain({"--methods=no-such-method", "--seeds=1"});
  EXPECT_NE(unknown.err.find("no-such-method"), std::string::npos)
      << unknown.err;
  const Result scenario =
      RunMain({"--methods=path-follower", "--scenario=no_such_scenario"});
  EXPECT_NE(scenario.err.find("no_such_scenario"), std::string::npos)
      << scenario.err;
}

TEST(AblationMain, PrintsUsageAndRegisteredNames) {
  const Result help = RunMain({"--help"});
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("--shard=I/N"), std::string::npos);
  const Result list = RunMain({"--list"});
  EXPECT_EQ(list.code, 0);
  for (const char* heading : {"propagators:", "risk measures:", "solvers:",
                              "presets:", "scenarios:"}) {
    EXPECT_NE(list.out.find(heading), std::string::npos) << heading;
  }
  EXPECT_NE(list.out.find("path-follower"), std::string::npos);
  EXPECT_NE(list.out.find("intersection_left_turn"), std::string::npos);
}

TEST(MakeJobs, NumbersJobsMethodMajorAndShardsThemDisjointly) {
  AblationOptions o;
  o.methods = {"a", "b", "c"};
  o.seeds = 5;
  o.first_seed = 10;
  const std::vector<AblationJob> jobs = MakeJobs(o);
  ASSERT_EQ(jobs.size(), 15u);
  EXPECT_EQ(jobs[7].method, "b");
  EXPECT_EQ(jobs[7].seed, 12u);
  EXPECT_EQ(jobs[7].index, 7);
  std::vector<int> seen(jobs.size(), 0);
  for (int i = 0; i < 4; ++i) {
    for (const AblationJob& j : ShardJobs(jobs, i, 4)) {
      EXPECT_EQ(j.index % 4, i);
      ++seen[j.index];
    }
  }
  for (int count : seen) EXPECT_EQ(count, 1);
}

TEST(ComputeSampleStats, MatchesHandComputedValues) {
  // 1..10: mean 5.5, sample variance 55/6, median 5.5, p95 at position
  // 0.95 * 9 = 8.55 -> 9 + 0.55 * (10 - 9) = 9.55.
  std::vector<double> v = {7, 3, 10, 1, 5, 9, 2, 8, 4, 6};
  const SampleStats s = ComputeSampleStats(v);
  EXPECT_EQ(s.count, 10);
  EXPECT_DOUBLE_EQ(s.mean, 5.5);
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(55.0 / 6.0));
  EXPECT_DOUBLE_EQ(s.median, 5.5);
  EXPECT_DOUBLE_EQ(s.p95, 9.55);
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 10.0);

  // {2, 4, 4, 4, 5, 5, 7, 9}: mean 5, squared deviations sum to 32, so the
  // sample std is sqrt(32 / 7); median (4 + 5) / 2; p95 at 6.65 -> 7 + 0.65
  // * 2.
  const SampleStats t = ComputeSampleStats({9, 4, 2, 5, 4, 7, 4, 5});
  EXPECT_DOUBLE_EQ(t.mean, 5.0);
  EXPECT_DOUBLE_EQ(t.std, std::sqrt(32.0 / 7.0));
  EXPECT_DOUBLE_EQ(t.median, 4.5);
  EXPECT_NEAR(t.p95, 8.3, 1e-12);

  const SampleStats one = ComputeSampleStats({3.25});
  EXPECT_EQ(one.count, 1);
  EXPECT_DOUBLE_EQ(one.mean, 3.25);
  EXPECT_DOUBLE_EQ(one.std, 0.0);
  EXPECT_DOUBLE_EQ(one.median, 3.25);
  EXPECT_DOUBLE_EQ(one.p95, 3.25);

  const SampleStats none = ComputeSampleStats({});
  EXPECT_EQ(none.count, 0);
  EXPECT_TRUE(std::isfinite(none.mean));
}

TEST(Summarize, CountsCollisionsAndPoolsStageTimesOverRuns) {
  std::vector<RunRecord> records = {
      MakeRecord("m", 0, 100.0, false, {1.0, 2.0}),
      MakeRecord("m", 1, 300.0, true, {3.0}),
      MakeRecord("m", 2, 200.0, false, {4.0, 5.0}),
      MakeRecord("other", 0, 1.0, false, {100.0})};
  RunRecord failed;
  failed.method = "m";
  failed.seed = 3;
  failed.error = "bad configuration";
  records.push_back(failed);

  const std::vector<MethodSummary> s = Summarize({"m", "other"}, records);
  ASSERT_EQ(s.size(), 2u);
  const MethodSummary& m = s[0];
  EXPECT_EQ(m.method, "m");
  EXPECT_EQ(m.runs, 3);
  EXPECT_EQ(m.failed_runs, 1);
  ASSERT_EQ(m.errors.size(), 1u);
  EXPECT_NE(m.errors[0].find("seed 3"), std::string::npos);
  EXPECT_EQ(m.collisions, 1);
  EXPECT_DOUBLE_EQ(m.total_cost.mean, 200.0);
  EXPECT_DOUBLE_EQ(m.total_cost.std, 100.0);
  EXPECT_EQ(m.total_cost_no_collision.count, 2);
  EXPECT_DOUBLE_EQ(m.total_cost_no_collision.mean, 150.0);
  // Stage times 1..5 from all runs: mean 3, median 3, max 5.
  EXPECT_EQ(m.stage_time_ms.count, 5);
  EXPECT_DOUBLE_EQ(m.stage_time_ms.mean, 3.0);
  EXPECT_DOUBLE_EQ(m.stage_time_ms.median, 3.0);
  EXPECT_DOUBLE_EQ(m.stage_time_ms.p95, 4.8);
  EXPECT_DOUBLE_EQ(m.stage_time_ms.max, 5.0);
  EXPECT_DOUBLE_EQ(m.max_safety_loss.mean, -20.0);
  EXPECT_DOUBLE_EQ(m.min_distance.mean, 2.0);
  EXPECT_EQ(m.fallback_stages, 3);
  EXPECT_EQ(m.infeasible_stages, 6);
  EXPECT_DOUBLE_EQ(m.max_violation, 0.3);
  EXPECT_EQ(s[1].runs, 1);
  EXPECT_DOUBLE_EQ(s[1].stage_time_ms.mean, 100.0);
}

AblationReport HandReport() {
  AblationReport report;
  report.scenario = "hand";
  report.methods = {"safe", "risky"};
  report.seeds = {0, 1};
  report.steps = 10;
  report.records = {MakeRecord("safe", 0, 100.0, false, {1.0}),
                    MakeRecord("safe", 1, 120.0, false, {3.0}),
                    MakeRecord("risky", 0, 50.0, true, {2.0}),
                    MakeRecord("risky", 1, 70.0, false, {2.0})};
  report.results = Summarize(report.methods, report.records);
  return report;
}

TEST(ReportToMarkdown, MarksCollidedMethodsAsInfinite) {
  const std::string md = ReportToMarkdown(HandReport(), true);
  std::istringstream lines(md);
  std::vector<std::string> rows;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("| ", 0) == 0) rows.push_back(line);
  }
  // Table I and the full table: a header and one row per method each.
  ASSERT_EQ(rows.size(), 6u) << md;
  // Costs in thousands, each run's mean stage time (1 and 3 ms) in seconds.
  EXPECT_EQ(rows[1],
            "| safe | 0.110 ± 0.014 | 0.002 ± 0.001 | -11.000 ± 1.414 |");
  EXPECT_EQ(rows[2],
            "| risky | inf (1/2 collided) | 0.002 ± 0.000 | -6.000 ± 1.414 |");
  rows.erase(rows.begin(), rows.begin() + 3);
  EXPECT_EQ(
      rows[1].rfind(
          "| safe | - | - | - | 2 | 0 | 110.0 ± 14.1 | 110.0 ± 14.1 |", 0),
      0u)
      << rows[1];
  EXPECT_EQ(
      rows[2].rfind(
          "| risky | - | - | - | 2 | 1 | inf (1/2 collided) | 70.0 ± 0.0 |", 0),
      0u)
      << rows[2];
  EXPECT_NE(rows[1].find("| 2.000 ± 1.414 | 2.000 | 2.900 | 3.000 |"),
            std::string::npos)
      << rows[1];
}

TEST(ReportToMarkdown, NamesCeresSettingsOtherThanThePresets) {
  AblationReport report = HandReport();
  const std::string presets = ReportToMarkdown(report, true);
  EXPECT_EQ(presets.find("Ceres"), std::string::npos) << presets;
  report.method_settings.ceres.line_search_interpolation = "bisection";
  report.method_settings.ceres.trust_region = "dogleg";
  report.method_settings.ceres.linear_solver = "dense_normal_cholesky";
  const std::string study = ReportToMarkdown(report, true);
  for (const char* phrase : {"Ceres' line search with bisection interpolation",
                             "Ceres' trust region dogleg",
                             "Ceres' linear solver dense_normal_cholesky"}) {
    EXPECT_NE(study.find(phrase), std::string::npos) << phrase << "\n" << study;
  }
}

TEST(ReportToMarkdown, NamesEveryOtherStudySettingInTheHeading) {
  AblationReport report = HandReport();
  const std::string presets = ReportToMarkdown(report, true);
  const std::string heading_end = ". Mean ± std over runs";
  const std::string presets_heading =
      presets.substr(0, presets.find(heading_end));
  const std::vector<std::string> phrases = {
      ", GP lengthscales >= 0.5",
      ", ego GP features ego_position_free",
      ", obstacle GP features obstacle_heading_trig",
      ", epsilon 0.9",
      ", theta 2",
      ", sqp's QP solver interior_point",
      ", multipliers shifted by one stage",
      ", hyperparameter fits in the background, taken up 5 stages on",
      ", hyperparameters refitted every 40 stages (the ego only)"};
  for (const std::string& phrase : phrases) {
    EXPECT_EQ(presets.find(phrase), std::string::npos) << phrase;
  }
  MethodSettings& m = report.method_settings;
  m.min_lengthscale = 0.5;
  m.ego_features = "ego_position_free";
  m.obstacle_features = "obstacle_heading_trig";
  m.epsilon = 0.9;
  m.theta = 2.0;
  m.sqp_qp_solver = "interior_point";
  m.shift_multipliers = true;
  m.fit_delay = 5;
  m.refit_every = 40;
  m.refit_models = "ego";
  const std::string study = ReportToMarkdown(report, true);
  // In this order, right after the presets' heading, and nowhere else.
  std::string expected = presets_heading;
  for (const std::string& phrase : phrases) expected += phrase;
  EXPECT_EQ(study.substr(0, study.find(heading_end)), expected);
}

TEST(ReportToCsv, WritesAHeaderAndOneRowPerMethod) {
  const std::string csv = ReportToCsv(HandReport(), true);
  std::istringstream lines(csv);
  std::vector<std::string> rows;
  for (std::string line; std::getline(lines, line);) rows.push_back(line);
  ASSERT_EQ(rows.size(), 3u) << csv;
  EXPECT_EQ(rows[0].rfind("scenario,method,propagation,risk,solver,runs,", 0),
            0u);
  EXPECT_EQ(
      rows[1].rfind("hand,safe,,,,2,0,0,110,14.14213562,110,14.14213562,2,", 0),
      0u)
      << rows[1];
  EXPECT_EQ(
      rows[2].rfind("hand,risky,,,,2,0,1,60,14.14213562,70,0,2,0,2,2,2,", 0),
      0u)
      << rows[2];
  // Same number of fields in every row.
  for (const std::string& row : rows) {
    EXPECT_EQ(std::count(row.begin(), row.end(), ','),
              std::count(rows[0].begin(), rows[0].end(), ','));
  }
}

TEST(ReportToJson, HasTheDocumentedSchema) {
  const Result r = RunMain(With(kShort, {"--format=json"}));
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.contains("scenario"));
  EXPECT_EQ(j["scenario"], "intersection_left_turn");
  EXPECT_EQ(j["seeds"], (std::vector<int>{0, 1, 2, 3}));
  ASSERT_EQ(j["results"].size(), 1u);
  const nlohmann::json& m = j["results"][0];
  for (const char* key :
       {"method", "propagation", "risk", "solver", "runs", "collisions",
        "total_cost", "stage_time_ms", "max_safety_loss", "min_distance",
        "fallback_stages", "max_violation"}) {
    EXPECT_TRUE(m.contains(key)) << key;
  }
  for (const char* key : {"mean", "std"}) {
    EXPECT_TRUE(m["total_cost"][key].is_number()) << key;
    EXPECT_TRUE(m["max_safety_loss"][key].is_number()) << key;
    EXPECT_TRUE(m["min_distance"][key].is_number()) << key;
  }
  for (const char* key : {"mean", "std", "median", "p95", "max"}) {
    EXPECT_TRUE(m["stage_time_ms"][key].is_number()) << key;
  }
  EXPECT_EQ(m["method"], "path-follower");
  EXPECT_EQ(m["runs"], 4);
  ASSERT_EQ(m["runs_detail"].size(), 4u);
  EXPECT_EQ(m["runs_detail"][0]["steps"], 30);
  // The table's mean is the mean of the per-run records.
  double sum = 0.0;
  for (const auto& run : m["runs_detail"])
    sum += run["total_cost"].get<double>();
  EXPECT_NEAR(m["total_cost"]["mean"].get<double>(), sum / 4.0, 1e-9 * sum);
  EXPECT_GT(m["stage_time_ms"]["max"].get<double>(), 0.0);
}

TEST(AblationMain, GivesTheSameResultsForAnyNumberOfThreads) {
  const std::vector<std::string> args =
      With(kShort, {"--format=json", "--no_timing", "--seeds=6"});
  const Result one = RunMain(With(args, {"--jobs=1"}));
  const Result two = RunMain(With(args, {"--jobs=2"}));
  const Result three = RunMain(With(args, {"--jobs=3"}));
  ASSERT_EQ(one.code, 0) << one.err;
  EXPECT_EQ(one.out, two.out);
  EXPECT_EQ(one.out, three.out);
  // Different seeds must actually change the runs, or the comparison
  // above proves nothing.
  const nlohmann::json j = nlohmann::json::parse(one.out);
  const auto& runs = j["results"][0]["runs_detail"];
  EXPECT_NE(runs[0]["max_safety_loss"], runs[1]["max_safety_loss"]);
  EXPECT_EQ(j["results"][0]["stage_time_ms"]["max"], 0.0);
}

TEST(AblationMain, MergedShardsEqualOneUnshardedRun) {
  const std::vector<std::string> args =
      With(kShort, {"--seeds=5", "--no_timing"});
  const std::string s0 = TempPath("shard0.json");
  const std::string s1 = TempPath("shard1.json");
  ASSERT_EQ(RunMain(With(args, {"--shard=0/2", "--output=" + s0})).code, 0);
  ASSERT_EQ(RunMain(With(args, {"--shard=1/2", "--output=" + s1})).code, 0);
  const nlohmann::json shard0 = nlohmann::json::parse(ReadFile(s0));
  EXPECT_EQ(shard0["records"].size(), 3u);  // jobs 0, 2, 4

  for (const char* format :
       {"--format=json", "--format=markdown", "--format=csv"}) {
    const Result whole = RunMain(With(args, {format}));
    ASSERT_EQ(whole.code, 0) << whole.err;
    const Result merged = RunMain({format, "--merge", s1, s0});
    ASSERT_EQ(merged.code, 0) << merged.err;
    EXPECT_EQ(whole.out, merged.out) << format;
  }
}

TEST(AblationMain, MergeKeepsTheTimingsOfTheRecords) {
  const std::vector<std::string> args = With(kShort, {"--seeds=3"});
  const std::string s0 = TempPath("timed0.json");
  const std::string s1 = TempPath("timed1.json");
  ASSERT_EQ(RunMain(With(args, {"--shard=0/2", "--output=" + s0})).code, 0);
  ASSERT_EQ(RunMain(With(args, {"--shard=1/2", "--output=" + s1})).code, 0);
  // Timings come from the records, so any order of the files gives the
  // same bytes, and they match the statistics of the pooled records.
  const Result a = RunMain({"--format=json", "--merge", s0, s1});
  const Result b = RunMain({"--format=json", "--merge", s1, s0});
  ASSERT_EQ(a.code, 0) << a.err;
  EXPECT_EQ(a.out, b.out);
  std::vector<double> times;
  for (const std::string& path : {s0, s1}) {
    const nlohmann::json shard = nlohmann::json::parse(ReadFile(path));
    for (const auto& rec : shard["records"]) {
      for (double t : rec["stage_time_ms"]) times.push_back(t);
    }
  }
  EXPECT_EQ(times.size(), 90u);
  const SampleStats expected = ComputeSampleStats(times);
  const nlohmann::json j = nlohmann::json::parse(a.out);
  EXPECT_DOUBLE_EQ(j["results"][0]["stage_time_ms"]["p95"].get<double>(),
                   expected.p95);
  EXPECT_DOUBLE_EQ(j["results"][0]["stage_time_ms"]["mean"].get<double>(),
                   expected.mean);
}

TEST(MergeShardFiles, RejectsIncompleteDuplicatedOrMismatchedShards) {
  const std::vector<std::string> args =
      With(kShort, {"--seeds=4", "--no_timing"});
  const std::string s0 = TempPath("m0.json");
  const std::string s1 = TempPath("m1.json");
  const std::string other = TempPath("other.json");
  ASSERT_EQ(RunMain(With(args, {"--shard=0/2", "--output=" + s0})).code, 0);
  ASSERT_EQ(RunMain(With(args, {"--shard=1/2", "--output=" + s1})).code, 0);
  ASSERT_EQ(
      RunMain(With(args, {"--steps=20", "--shard=1/2", "--output=" + other}))
          .code,
      0);
  // The same scenario named by its file on another machine merges; another
  // scenario does not.
  const std::string by_path = TempPath("by_path.json");
  const std::string highway = TempPath("highway.json");
  ASSERT_EQ(RunMain(With(args, {"--shard=1/2", "--output=" + by_path,
                                "--scenario=" + ScenarioDirectory() +
                                    "/intersection_left_turn.yaml"}))
                .code,
            0);
  ASSERT_EQ(RunMain(With(args, {"--shard=1/2", "--output=" + highway,
                                "--scenario=highway_cut_in"}))
                .code,
            0);
  AblationReport report;
  std::string error;
  EXPECT_TRUE(MergeShardFiles({s0, by_path}, &report, &error)) << error;
  EXPECT_FALSE(MergeShardFiles({s0, highway}, &report, &error));
  EXPECT_NE(error.find("scenario"), std::string::npos) << error;
  EXPECT_FALSE(MergeShardFiles({s0}, &report, &error));
  EXPECT_NE(error.find("missing"), std::string::npos) << error;
  EXPECT_FALSE(MergeShardFiles({s0, s1, s1}, &report, &error));
  EXPECT_NE(error.find("also in"), std::string::npos) << error;
  EXPECT_FALSE(MergeShardFiles({s0, other}, &report, &error));
  EXPECT_NE(error.find("steps"), std::string::npos) << error;
  // Shards of another Ceres configuration do not merge with these; among
  // themselves they do, and the merged report carries it.
  const std::string c0 = TempPath("c0.json");
  const std::string c1 = TempPath("c1.json");
  const std::string cholesky = "--ceres_linear_solver=dense_normal_cholesky";
  ASSERT_EQ(
      RunMain(With(args, {cholesky, "--shard=0/2", "--output=" + c0})).code, 0);
  ASSERT_EQ(
      RunMain(With(args, {cholesky, "--shard=1/2", "--output=" + c1})).code, 0);
  EXPECT_FALSE(MergeShardFiles({s0, c1}, &report, &error));
  EXPECT_NE(error.find("ceres_linear_solver"), std::string::npos) << error;
  ASSERT_TRUE(MergeShardFiles({c0, c1}, &report, &error)) << error;
  EXPECT_EQ(report.method_settings.ceres.linear_solver,
            "dense_normal_cholesky");
  EXPECT_EQ(report.method_settings.ceres.trust_region, "levenberg_marquardt");
  // The same for sqp's QP solver; shards written before the key solved
  // with the interior-point QP.
  const std::string q1 = TempPath("q1.json");
  ASSERT_EQ(RunMain(With(args, {"--sqp_qp_solver=interior_point", "--shard=1/2",
                                "--output=" + q1}))
                .code,
            0);
  EXPECT_FALSE(MergeShardFiles({s0, q1}, &report, &error));
  EXPECT_NE(error.find("sqp_qp_solver"), std::string::npos) << error;
  // The texts of s0 and s1 as the versions before the given keys wrote
  // them.
  auto without = [&](const std::vector<std::string>& keys) {
    std::vector<std::string> texts;
    for (const std::string& path : {s0, s1}) {
      std::ifstream in(path);
      nlohmann::json shard = nlohmann::json::parse(in);
      for (const std::string& key : keys) shard["config"].erase(key);
      texts.push_back(shard.dump());
    }
    return texts;
  };
  ASSERT_TRUE(MergeShardTexts(without({"sqp_qp_solver"}),
                              {"old0.json", "old1.json"}, &report, &error))
      << error;
  EXPECT_EQ(report.method_settings.sqp_qp_solver, "interior_point");
  ASSERT_TRUE(MergeShardFiles({s0, s1}, &report, &error)) << error;
  EXPECT_EQ(report.method_settings.sqp_qp_solver, "dual_active_set");
  // The same for the risk parameters; shards written before their keys
  // used the presets' values.
  const std::string t1 = TempPath("t1.json");
  ASSERT_EQ(
      RunMain(With(args, {"--theta=0.5", "--shard=1/2", "--output=" + t1}))
          .code,
      0);
  EXPECT_FALSE(MergeShardFiles({s0, t1}, &report, &error));
  EXPECT_NE(error.find("theta"), std::string::npos) << error;
  report = AblationReport();
  ASSERT_TRUE(MergeShardTexts(without({"epsilon", "theta"}),
                              {"old0.json", "old1.json"}, &report, &error))
      << error;
  EXPECT_EQ(report.method_settings.epsilon, 0.95);
  EXPECT_EQ(report.method_settings.theta, 0.1);
  // And for the shifted multipliers; shards before the key kept them at
  // their index.
  const std::string h1 = TempPath("h1.json");
  ASSERT_EQ(RunMain(With(args, {"--shift_multipliers", "--shard=1/2",
                                "--output=" + h1}))
                .code,
            0);
  EXPECT_FALSE(MergeShardFiles({s0, h1}, &report, &error));
  EXPECT_NE(error.find("shift_multipliers"), std::string::npos) << error;
  report = AblationReport();
  report.method_settings.shift_multipliers = true;
  ASSERT_TRUE(MergeShardTexts(without({"shift_multipliers"}),
                              {"old0.json", "old1.json"}, &report, &error))
      << error;
  EXPECT_FALSE(report.method_settings.shift_multipliers);
  // And for the fits in the background; shards before the key fitted
  // within the stage.
  const std::string d1 = TempPath("d1.json");
  ASSERT_EQ(
      RunMain(With(args, {"--fit_delay=2", "--shard=1/2", "--output=" + d1}))
          .code,
      0);
  EXPECT_FALSE(MergeShardFiles({s0, d1}, &report, &error));
  EXPECT_NE(error.find("fit_delay"), std::string::npos) << error;
  report = AblationReport();
  report.method_settings.fit_delay = 2;
  ASSERT_TRUE(MergeShardTexts(without({"fit_delay"}),
                              {"old0.json", "old1.json"}, &report, &error))
      << error;
  EXPECT_EQ(report.method_settings.fit_delay, 0);
  const std::string r1 = TempPath("r1.json");
  ASSERT_EQ(
      RunMain(With(args, {"--refit_every=9", "--shard=1/2", "--output=" + r1}))
          .code,
      0);
  EXPECT_FALSE(MergeShardFiles({s0, r1}, &report, &error));
  EXPECT_NE(error.find("refit_every"), std::string::npos) << error;
  report = AblationReport();
  report.method_settings.refit_every = 9;
  ASSERT_TRUE(MergeShardTexts(without({"refit_every"}),
                              {"old0.json", "old1.json"}, &report, &error))
      << error;
  EXPECT_EQ(report.method_settings.refit_every, 0);
  // And for which models refit; shards before the key refitted all.
  const std::string e1 = TempPath("refit_ego1.json");
  ASSERT_EQ(RunMain(With(args, {"--refit_every=9", "--refit_models=ego",
                                "--shard=1/2", "--output=" + e1}))
                .code,
            0);
  const std::string r0 = TempPath("refit0.json");
  ASSERT_EQ(
      RunMain(With(args, {"--refit_every=9", "--shard=0/2", "--output=" + r0}))
          .code,
      0);
  ASSERT_TRUE(MergeShardFiles({r0, r1}, &report, &error)) << error;
  EXPECT_FALSE(MergeShardFiles({r0, e1}, &report, &error));
  EXPECT_NE(error.find("refit_models"), std::string::npos) << error;
  report = AblationReport();
  report.method_settings.refit_models = "ego";
  ASSERT_TRUE(MergeShardTexts(without({"refit_models"}),
                              {"old0.json", "old1.json"}, &report, &error))
      << error;
  EXPECT_EQ(report.method_settings.refit_models, "all");
  // And for the feature maps; shards before the keys used the paper's.
  const std::string f1 = TempPath("features1.json");
  ASSERT_EQ(RunMain(With(args, {"--ego_features=ego_position_free",
                                "--obstacle_features=obstacle_heading_trig",
                                "--shard=1/2", "--output=" + f1}))
                .code,
            0);
  EXPECT_FALSE(MergeShardFiles({s0, f1}, &report, &error));
  EXPECT_NE(error.find("features"), std::string::npos) << error;
  report = AblationReport();
  report.method_settings.ego_features = "ego_position_free";
  report.method_settings.obstacle_features = "obstacle_heading_trig";
  ASSERT_TRUE(MergeShardTexts(without({"ego_features", "obstacle_features"}),
                              {"old0.json", "old1.json"}, &report, &error))
      << error;
  EXPECT_EQ(report.method_settings.ego_features, "identity");
  EXPECT_EQ(report.method_settings.obstacle_features, "obstacle_xyv");
  EXPECT_FALSE(
      MergeShardTexts({"{\"format\": 3}"}, {"bad.json"}, &report, &error));
  EXPECT_NE(error.find("bad.json"), std::string::npos) << error;
  EXPECT_FALSE(MergeShardTexts({"not json"}, {"junk.json"}, &report, &error));
  EXPECT_NE(error.find("junk.json"), std::string::npos) << error;
  EXPECT_EQ(RunMain({"--merge", s0}).code, 2);
  ASSERT_TRUE(MergeShardFiles({s1, s0}, &report, &error)) << error;
  EXPECT_EQ(report.records.size(), 4u);
  EXPECT_EQ(report.results[0].runs, 4);
}

TEST(AblationMain, WritesOneTrajectoryLogPerRun) {
  const std::string dir = TempPath("trajectories");
  std::filesystem::remove_all(dir);
  const Result r = RunMain(With(kShort, {"--seeds=2", "--trajectories=" + dir,
                                         "--output=" + TempPath("table.md")}));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.out.empty());
  for (int seed : {0, 1}) {
    const std::string log =
        ReadFile(dir + "/" + TrajectoryFileName("path-follower", seed));
    EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 30) << seed;
    // The path follower solves nothing: no evaluation time, and no linear
    // algebra reported (-1).
    const nlohmann::json first =
        nlohmann::json::parse(log.substr(0, log.find('\n')));
    EXPECT_EQ(first.at("evaluation_ms").get<double>(), 0.0) << seed;
    EXPECT_EQ(first.at("linear_solver_ms").get<double>(), -1.0) << seed;
  }
  EXPECT_EQ(TrajectoryFileName("ut/cvar_moment/ipopt", 7),
            "ut+cvar_moment+ipopt_seed7.jsonl");
  const std::string table = ReadFile(TempPath("table.md"));
  EXPECT_NE(table.find("| path-follower |"), std::string::npos) << table;
}

TEST(AblationMain, ReportsAFailedRunAndStillWritesTheRest) {
  // A directory where seed 1's trajectory log should go makes that run
  // fail inside the closed loop; the other runs must still be reported.
  const std::string dir = TempPath("failing_trajectories");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir + "/" +
                                      TrajectoryFileName("path-follower", 1));
  const Result r = RunMain(
      With(kShort, {"--seeds=3", "--format=json", "--trajectories=" + dir}));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("seed 1: FAILED"), std::string::npos) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const nlohmann::json& m = j["results"][0];
  EXPECT_EQ(m["runs"], 2);
  EXPECT_EQ(m["failed_runs"], 1);
  ASSERT_EQ(m["errors"].size(), 1u);
  EXPECT_NE(m["errors"][0].get<std::string>().find("seed 1"),
            std::string::npos);
  EXPECT_TRUE(m["total_cost"]["mean"].is_number());

  const Result md =
      RunMain(With(kShort, {"--seeds=3", "--trajectories=" + dir}));
  EXPECT_EQ(md.code, 1);
  EXPECT_NE(md.out.find("| 2 (+1 failed) |"), std::string::npos) << md.out;
  EXPECT_NE(md.out.find("Failed runs:"), std::string::npos) << md.out;
}

TEST(AblationMain, RunsTheScenarioLengthWhenStepsIsNotGiven) {
  std::string error;
  const std::optional<Scenario> scenario =
      LoadScenario("static_obstacle", &error);
  ASSERT_TRUE(scenario) << error;
  const Result r =
      RunMain({"--methods=path-follower", "--seeds=1", "--format=json",
               "--quiet", "--scenario=static_obstacle"});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["scenario"], scenario->name);
  EXPECT_EQ(j["steps"], scenario->steps);
  const nlohmann::json& run = j["results"][0]["runs_detail"][0];
  // A run stops early only when stop_on_collision is set.
  EXPECT_EQ(run["steps"], scenario->steps);
}

// One short run of DR-UT-MPC with ten learned stages after the window
// fills (M = 50), with extra flags; its JSON output.
nlohmann::json ShortLearnedRun(const std::vector<std::string>& extra) {
  const std::vector<std::string> args = {"--methods=dr-ut-mpc",
                                         "--seeds=1",
                                         "--steps=60",
                                         "--format=json",
                                         "--quiet",
                                         "--no_timing",
                                         "--scenario=static_obstacle"};
  const Result r = RunMain(With(args, extra));
  EXPECT_EQ(r.code, 0) << r.err;
  return nlohmann::json::parse(r.out);
}

TEST(AblationMain, PassesTheLengthscaleFloorToTheLearnedModels) {
  // A floor far above the lengthscales the fit chooses changes the models,
  // and so the run.
  const nlohmann::json a = ShortLearnedRun({});
  const nlohmann::json b = ShortLearnedRun({"--min_lengthscale=5"});
  EXPECT_EQ(a["min_lengthscale"], 0.0);
  EXPECT_EQ(b["min_lengthscale"], 5.0);
  EXPECT_NE(a["results"][0]["runs_detail"][0]["total_cost"],
            b["results"][0]["runs_detail"][0]["total_cost"]);
}

TEST(AblationMain, PassesEachCeresSettingToTheSolver) {
  // Another backtracking step, trust region or linear solver gives other
  // iterates, and so another run; the JSON names the setting.
  const nlohmann::json a = ShortLearnedRun({});
  EXPECT_EQ(a["ceres_line_search_interpolation"], "cubic");
  EXPECT_EQ(a["ceres_trust_region"], "levenberg_marquardt");
  EXPECT_EQ(a["ceres_linear_solver"], "dense_qr");
  const std::vector<std::pair<std::string, std::string>> studies = {
      {"ceres_line_search_interpolation", "quadratic"},
      {"ceres_trust_region", "dogleg"},
      {"ceres_linear_solver", "dense_normal_cholesky"}};
  for (const auto& [key, value] : studies) {
    const nlohmann::json b = ShortLearnedRun({"--" + key + "=" + value});
    EXPECT_EQ(b[key], value);
    EXPECT_NE(a["results"][0]["runs_detail"][0]["total_cost"],
              b["results"][0]["runs_detail"][0]["total_cost"])
        << key;
  }
}

TEST(AblationMain, PassesTheQpSolverToSqp) {
  // The interior-point QP stops inside the feasible set, the dual active
  // set on its boundary: other steps, and so another run of an sqp method;
  // a ceres_al method is the same run with either.
  for (const std::string method : {"dr-ut-mpc@sqp", "dr-ut-mpc"}) {
    const std::string m = "--methods=" + method;
    const nlohmann::json a = ShortLearnedRun({m});
    const nlohmann::json b =
        ShortLearnedRun({m, "--sqp_qp_solver=interior_point"});
    EXPECT_EQ(a["sqp_qp_solver"], "dual_active_set");
    EXPECT_EQ(b["sqp_qp_solver"], "interior_point");
    const nlohmann::json& ra = a["results"][0]["runs_detail"][0];
    const nlohmann::json& rb = b["results"][0]["runs_detail"][0];
    if (method == "dr-ut-mpc") {
      EXPECT_EQ(ra, rb);
    } else {
      EXPECT_NE(ra["total_cost"], rb["total_cost"]);
    }
  }
}

TEST(AblationMain, PassesTheRiskParametersToEveryMethod) {
  // Another confidence level and Wasserstein radius change the risk that
  // DR-UT-MPC and CVaR-MPC predict for their plans (paper eq. 14, and the
  // moment bound of CVaR), whether or not the constraint binds in these 60
  // steps; Vanilla-MPC, whose measure is the mean, runs the same. The
  // report records both parameters.
  for (const std::string method : {"dr-ut-mpc", "cvar-mpc", "vanilla-mpc"}) {
    const std::string m = "--methods=" + method;
    const std::string dir_a = TempPath("risk_default_" + method);
    const std::string dir_b = TempPath("risk_changed_" + method);
    const nlohmann::json a = ShortLearnedRun({m, "--trajectories=" + dir_a});
    const nlohmann::json b = ShortLearnedRun(
        {m, "--theta=2", "--epsilon=0.8", "--trajectories=" + dir_b});
    EXPECT_EQ(a["theta"], 0.1);
    EXPECT_EQ(a["epsilon"], 0.95);
    EXPECT_EQ(b["theta"], 2.0);
    EXPECT_EQ(b["epsilon"], 0.8);
    std::istringstream log_a(
        ReadFile(dir_a + "/" + TrajectoryFileName(method, 0)));
    std::istringstream log_b(
        ReadFile(dir_b + "/" + TrajectoryFileName(method, 0)));
    int steps = 0, differing = 0;
    for (std::string la, lb; std::getline(log_a, la) && std::getline(log_b, lb);
         ++steps) {
      const nlohmann::json sa = nlohmann::json::parse(la);
      const nlohmann::json sb = nlohmann::json::parse(lb);
      if (sa["predicted_risk"] != sb["predicted_risk"]) ++differing;
    }
    EXPECT_EQ(steps, 60) << method;
    if (method == "vanilla-mpc") {
      EXPECT_EQ(differing, 0) << method;
      EXPECT_EQ(a["results"][0]["runs_detail"][0],
                b["results"][0]["runs_detail"][0]);
    } else {
      EXPECT_GT(differing, 0) << method;
    }
  }
}

TEST(AblationMain, PassesTheMultiplierShiftToTheController) {
  // Shifted multipliers start the solves elsewhere, so the run differs once
  // the risk constraints carry multipliers; the report records the choice.
  const nlohmann::json a = ShortLearnedRun({});
  const nlohmann::json b = ShortLearnedRun({"--shift_multipliers"});
  EXPECT_EQ(a["shift_multipliers"], false);
  EXPECT_EQ(b["shift_multipliers"], true);
  EXPECT_NE(a["results"][0]["runs_detail"][0]["total_cost"],
            b["results"][0]["runs_detail"][0]["total_cost"]);
}

TEST(AblationMain, PassesTheFitDelayToTheController) {
  // The window fills at stage 50; with the fit taken up 4 stages on, the
  // first stage to plan with the learned models is 54, where it is 50
  // within the stage. The report records the delay, and refuses one below 0.
  std::map<int, int> first_learning;
  for (const int delay : {0, 4}) {
    const std::string dir = TempPath("fit_delay_" + std::to_string(delay));
    const nlohmann::json run = ShortLearnedRun(
        {"--fit_delay=" + std::to_string(delay), "--trajectories=" + dir});
    EXPECT_EQ(run["fit_delay"], delay);
    std::istringstream log(
        ReadFile(dir + "/" + TrajectoryFileName("dr-ut-mpc", 0)));
    int step = 0;
    first_learning[delay] = -1;
    for (std::string line; std::getline(log, line); ++step) {
      const bool learning = nlohmann::json::parse(line)["learning"];
      if (learning && first_learning[delay] < 0) first_learning[delay] = step;
      // Once learning, always learning (nothing resets the windows here).
      if (first_learning[delay] >= 0) {
        EXPECT_TRUE(learning) << step;
      }
    }
    EXPECT_EQ(step, 60);
  }
  EXPECT_EQ(first_learning[0], 50);
  EXPECT_EQ(first_learning[4], 54);
  const Result bad = RunMain({"--fit_delay=-1", "--methods=dr-ut-mpc"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("--fit_delay must be >= 0"), std::string::npos)
      << bad.err;
}

TEST(AblationMain, PassesTheRefitPeriodToTheController) {
  // The windows fill at stage 50 and, every 5 stages after the first fit,
  // the hyperparameters are refitted; the car crosses, so its forecast
  // changes with them. Refitted within the stage, the forecasts are those
  // of the single fit up to stage 54 and differ from stage 55 on; with the
  // fits taken up 2 stages on (the first at 52) the refit starts at 55 and
  // is taken up at 57. The report records the period; one not above the
  // delay is refused.
  auto run = [](const std::vector<std::string>& extra, const std::string& tag,
                nlohmann::json* report) {
    const std::string dir = TempPath("refit_" + tag);
    const std::vector<std::string> args = {"--methods=dr-ut-mpc@sqp:2",
                                           "--seeds=1",
                                           "--steps=62",
                                           "--format=json",
                                           "--quiet",
                                           "--no_timing",
                                           "--trajectories=" + dir};
    const Result r = RunMain(With(args, extra));
    EXPECT_EQ(r.code, 0) << r.err;
    *report = nlohmann::json::parse(r.out);
    std::vector<nlohmann::json> forecasts;
    std::istringstream log(
        ReadFile(dir + "/" + TrajectoryFileName("dr-ut-mpc@sqp:2", 0)));
    for (std::string line; std::getline(log, line);) {
      forecasts.push_back(nlohmann::json::parse(line)["predicted_obstacles"]);
    }
    EXPECT_EQ(forecasts.size(), 62u) << tag;
    return forecasts;
  };
  auto first_difference = [](const std::vector<nlohmann::json>& a,
                             const std::vector<nlohmann::json>& b) {
    for (size_t k = 0; k < std::min(a.size(), b.size()); ++k) {
      if (a[k] != b[k]) return static_cast<int>(k);
    }
    return -1;
  };
  nlohmann::json once, refit, delayed_once, delayed_refit;
  const auto f_once = run({}, "once", &once);
  const auto f_refit = run({"--refit_every=5"}, "refit", &refit);
  const auto f_delayed_once = run({"--fit_delay=2"}, "delayed", &delayed_once);
  const auto f_delayed_refit = run({"--fit_delay=2", "--refit_every=5"},
                                   "delayed_refit", &delayed_refit);
  EXPECT_EQ(once["refit_every"], 0);
  EXPECT_EQ(refit["refit_every"], 5);
  EXPECT_EQ(delayed_refit["refit_every"], 5);
  EXPECT_EQ(delayed_refit["fit_delay"], 2);
  EXPECT_EQ(first_difference(f_once, f_refit), 55);
  EXPECT_EQ(first_difference(f_delayed_once, f_delayed_refit), 57);
  const Result bad =
      RunMain({"--refit_every=3", "--fit_delay=3", "--methods=dr-ut-mpc"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("--fit_delay (3) must be below refit_every (3)"),
            std::string::npos)
      << bad.err;
}

TEST(AblationMain, EndsRunsAtTheFirstCollisionWhenAsked) {
  // The path follower ignores the crossing car of intersection_left_turn.
  const std::vector<std::string> args = {"--methods=path-follower", "--seeds=1",
                                         "--format=json", "--quiet"};
  const Result full = RunMain(args);
  ASSERT_EQ(full.code, 0) << full.err;
  const nlohmann::json a =
      nlohmann::json::parse(full.out)["results"][0]["runs_detail"][0];
  if (!a["collided"].get<bool>()) GTEST_SKIP() << "no collision to stop at";
  const Result stopped = RunMain(With(args, {"--stop_on_collision"}));
  ASSERT_EQ(stopped.code, 0) << stopped.err;
  const nlohmann::json j = nlohmann::json::parse(stopped.out);
  EXPECT_TRUE(j["stop_on_collision"].get<bool>());
  const nlohmann::json& b = j["results"][0]["runs_detail"][0];
  EXPECT_TRUE(b["collided"].get<bool>());
  EXPECT_EQ(b["collision_time"], a["collision_time"]);
  EXPECT_LT(b["steps"].get<int>(), a["steps"].get<int>());
  EXPECT_EQ(j["results"][0]["collisions"], 1);
}

// Fails in Reset, as a controller with a bad configuration does.
class RejectingController final : public Controller {
 public:
  std::string name() const override { return "rejecting"; }
  bool Reset(const Scenario&, std::string* error) override {
    *error = "RejectingController: horizon must be >= 1, got 0";
    return false;
  }
  Input Compute(const std::vector<Observation>&, StageReport*) override {
    return Input::Zero();
  }
};

// Throws in the middle of a run.
class ThrowingController final : public Controller {
 public:
  std::string name() const override { return "throwing"; }
  bool Reset(const Scenario&, std::string*) override { return true; }
  Input Compute(const std::vector<Observation>& history,
                StageReport*) override {
    if (history.size() > 5) throw std::runtime_error("solver blew up");
    return Input::Zero();
  }
};

TEST(RunJobs, TurnsResetErrorsAndExceptionsIntoFailedRunsOnly) {
  std::string error;
  const std::optional<Scenario> scenario =
      LoadScenario("intersection_left_turn", &error);
  ASSERT_TRUE(scenario) << error;
  AblationOptions o;
  o.methods = {"path-follower"};
  o.seeds = 4;
  const std::vector<AblationJob> jobs = MakeJobs(o);
  RunSettings settings;
  settings.steps = 30;
  settings.controller_factory =
      [](const AblationJob& job, RunRecord* record,
         std::string* error) -> std::unique_ptr<Controller> {
    record->solver = "test";
    if (job.seed == 1) return std::make_unique<RejectingController>();
    if (job.seed == 2) return std::make_unique<ThrowingController>();
    if (job.seed == 3) {
      *error = "cannot build seed 3";
      return nullptr;
    }
    return std::make_unique<PathFollower>();
  };
  for (int threads : {1, 2}) {
    const std::vector<RunRecord> r =
        RunJobs(*scenario, jobs, settings, threads, {});
    ASSERT_EQ(r.size(), 4u);
    EXPECT_TRUE(r[0].ok) << r[0].error;
    EXPECT_EQ(r[0].metrics.steps, 30);
    EXPECT_EQ(r[0].solver, "test");
    EXPECT_FALSE(r[1].ok);
    EXPECT_NE(r[1].error.find("horizon must be >= 1"), std::string::npos)
        << r[1].error;
    EXPECT_FALSE(r[2].ok);
    EXPECT_NE(r[2].error.find("solver blew up"), std::string::npos)
        << r[2].error;
    EXPECT_FALSE(r[3].ok);
    EXPECT_EQ(r[3].error, "cannot build seed 3");
    const std::vector<MethodSummary> s = Summarize(o.methods, r);
    EXPECT_EQ(s[0].runs, 1);
    EXPECT_EQ(s[0].failed_runs, 3);
  }
}

TEST(AblationMain, ReportsProgressWithAnEta) {
  const Result r =
      RunMain({"--methods=path-follower", "--seeds=2", "--steps=10"});
  ASSERT_EQ(r.code, 0);
  EXPECT_NE(r.err.find("[1/2] path-follower seed"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("[2/2]"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("ETA"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace riskmpc
