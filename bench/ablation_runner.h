// The ablation runner: closed loops for every requested (method, seed) pair
// on one scenario, summarized per method in the style of the paper's Table I
// (total cost, per-stage controller time, maximum safety loss, collisions,
// fallbacks, minimum distance, constraint violation), written as markdown,
// JSON or CSV. Runs can be spread over threads (--jobs) and over machines
// (--shard=I/N writes raw per-run records, --merge turns any complete set of
// shard files into the same table as one unsharded run). docs/ablation.md
// documents the flags and the JSON schema.
//
//   std::ostringstream out, err;
//   int code = riskmpc::AblationMain(
//       {"--methods=path-follower", "--seeds=3", "--steps=30",
//        "--format=json"},
//       out, err);
//   // code: 0 success, 1 some runs failed (output still written),
//   // 2 bad flags or inputs (message on err).
#ifndef RISKMPC_BENCH_ABLATION_RUNNER_H_
#define RISKMPC_BENCH_ABLATION_RUNNER_H_

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "riskmpc/core/closed_loop.h"
#include "riskmpc/solvers/methods.h"

namespace riskmpc {

enum class AblationFormat { kMarkdown, kJson, kCsv };

// Everything the command line can set. Defaults are the paper's experiment.
struct AblationOptions {
  // Shipped scenario name or a path to a YAML file.
  std::string scenario = "intersection_left_turn";
  // Presets or "propagation/risk/solver" combinations, in table order.
  std::vector<std::string> methods = {"vanilla-mpc", "mean-mpc", "cvar-mpc",
                                      "dr-ut-mpc"};
  int seeds = 20;           // number of seeds per method, >= 1
  uint64_t first_seed = 0;  // seeds are first_seed .. first_seed + seeds - 1
  int jobs = 1;             // worker threads, >= 1
  int steps = -1;           // closed-loop steps; -1: the scenario's
  bool stop_on_collision = false;  // end a run at its first collision
  // What every method of the run gets beside its name: the presets' by
  // default; --epsilon, --theta, --min_lengthscale, the --ceres_* flags,
  // --sqp_qp_solver and --shift_multipliers change it for a study.
  MethodSettings method_settings;
  AblationFormat format = AblationFormat::kMarkdown;
  std::string output;        // file to write; empty: standard output
  std::string trajectories;  // directory for per-run JSON lines; empty: none
  bool timing = true;        // false (--no_timing): timing fields are zero
  bool quiet = false;        // no progress lines on stderr
  bool list = false;         // print the registered names and exit
  bool help = false;         // print the usage and exit
  int shard_index = -1;      // >= 0: run only jobs with index % count == it
  int shard_count = 0;
  std::vector<std::string> merge_files;  // non-empty: merge shard files

  bool sharded() const { return shard_index >= 0; }
  bool merging() const { return !merge_files.empty(); }
  // Structural checks (ranges, conflicting modes); names of methods and
  // scenarios are checked against the registries by AblationMain.
  bool IsValid(std::string* error) const;
};

// Parses the command-line arguments (without the program name). Accepts
// "--flag=value" and "--flag value"; "--merge" takes every following
// argument that does not start with "--". On failure returns false with a
// message naming the flag and the value.
bool ParseAblationFlags(const std::vector<std::string>& args,
                        AblationOptions* options, std::string* error);
std::string AblationUsage();
// The registered propagators, risk measures, solvers, presets and scenarios.
std::string AblationListing();

// One closed loop. Jobs are numbered method-major: index = method_index *
// seeds + (seed - first_seed), so the numbering is independent of sharding
// and threading.
struct AblationJob {
  int index = 0;
  int method_index = 0;
  std::string method;
  uint64_t seed = 0;
};

std::vector<AblationJob> MakeJobs(const AblationOptions& options);
// The jobs whose index is congruent to shard_index modulo shard_count.
std::vector<AblationJob> ShardJobs(const std::vector<AblationJob>& jobs,
                                   int shard_index, int shard_count);

// The raw outcome of one job: what shard files hold and what every
// statistic is computed from.
struct RunRecord {
  int job = 0;
  std::string method;
  std::string propagation;
  std::string risk;
  std::string solver;
  uint64_t seed = 0;
  bool ok = false;
  std::string error;  // set when !ok
  RunMetrics metrics;
};

// Builds the controller of one job and names its parts in the record
// (propagation, risk, solver); nullptr with *error on failure.
using JobControllerFactory = std::function<std::unique_ptr<Controller>(
    const AblationJob& job, RunRecord* record, std::string* error)>;

struct RunSettings {
  int steps = -1;
  bool stop_on_collision = false;
  MethodSettings method_settings;  // AblationOptions::method_settings
  std::string trajectories;        // directory, or empty
  // Empty: ParseMethod and CreateController of solvers/methods.h.
  JobControllerFactory controller_factory;
};

// Runs the jobs on `threads` threads, each job with its own controller.
// Results are stored by position in `jobs`, so they do not depend on the
// number of threads. A run that fails (no controller, Reset or the closed
// loop returning an error, an exception) becomes a record with ok == false;
// the other runs go on. `on_done` (may be empty) is called after each job,
// from the worker thread, serialized by the runner.
std::vector<RunRecord> RunJobs(
    const Scenario& scenario, const std::vector<AblationJob>& jobs,
    const RunSettings& settings, int threads,
    const std::function<void(const RunRecord&)>& on_done);

// Sample statistics of a vector: std is the sample standard deviation
// (n - 1 in the denominator, 0 for one value); median and p95 interpolate
// linearly between order statistics (position q * (n - 1)).
struct SampleStats {
  int count = 0;
  double mean = 0.0;
  double std = 0.0;
  double median = 0.0;
  double p95 = 0.0;
  double min = 0.0;
  double max = 0.0;
};
SampleStats ComputeSampleStats(std::vector<double> values);
// Linear-interpolation quantile of sorted values, q in [0, 1].
double SortedQuantile(const std::vector<double>& sorted, double q);

// Per-method statistics over its successful runs.
struct MethodSummary {
  std::string method;
  std::string propagation;
  std::string risk;
  std::string solver;
  int runs = 0;                     // successful runs
  int failed_runs = 0;              // controller or run errors
  std::vector<std::string> errors;  // "seed k: message"
  int collisions = 0;
  SampleStats total_cost;               // over all successful runs
  SampleStats total_cost_no_collision;  // over the runs without collision
  SampleStats stage_time_ms;            // over every stage of every run
  // Each run's mean stage time, over runs: the paper's "average computation
  // time per stage (mean ± std)" of Table I.
  SampleStats run_stage_time_ms;
  SampleStats max_safety_loss;
  SampleStats min_distance;
  SampleStats progress;
  int fallback_stages = 0;
  int infeasible_stages = 0;
  int replaced_controls = 0;
  int lane_violation_steps = 0;
  double max_violation = 0.0;
};

// The whole result: what the writers print.
struct AblationReport {
  std::string scenario;               // the scenario's name
  std::string scenario_flag;          // as given on the command line
  uint64_t scenario_fingerprint = 0;  // hash of the scenario's YAML form
  std::vector<std::string> methods;
  std::vector<uint64_t> seeds;
  int steps = 0;  // closed-loop steps requested
  bool stop_on_collision = false;
  MethodSettings method_settings;  // AblationOptions::method_settings
  // False when the records hold no timings (shards written with
  // --no_timing): timing fields are then written as zero.
  bool timing = true;
  std::vector<RunRecord> records;  // by job index
  std::vector<MethodSummary> results;
};

// Groups the records by method (in `methods` order) and computes the
// statistics.
std::vector<MethodSummary> Summarize(const std::vector<std::string>& methods,
                                     const std::vector<RunRecord>& records);

// Writers. With timing == false every timing field is written as zero, so
// that outputs for the same seeds compare byte for byte.
std::string ReportToJson(const AblationReport& report, bool timing);
std::string ReportToMarkdown(const AblationReport& report, bool timing);
std::string ReportToCsv(const AblationReport& report, bool timing);

// Shard files: the configuration plus the raw records of one slice.
std::string ShardToJson(const AblationReport& report, int shard_index,
                        int shard_count, bool timing);
// Reads shard files, checks that they share scenario and configuration and
// that together they hold every job exactly once, and rebuilds the report.
bool MergeShardFiles(const std::vector<std::string>& paths,
                     AblationReport* report, std::string* error);
bool MergeShardTexts(const std::vector<std::string>& texts,
                     const std::vector<std::string>& names,
                     AblationReport* report, std::string* error);

// File name of a run's trajectory log: "<method>_seed<k>.jsonl" with '/'
// in the method name replaced by '+'.
std::string TrajectoryFileName(const std::string& method, uint64_t seed);

// The command-line program. Exit codes: 0 success; 1 some runs failed (the
// table of what completed is still written, errors listed in it); 2 bad
// flags, unknown names, unreadable or inconsistent shard files, unwritable
// output.
int AblationMain(const std::vector<std::string>& args, std::ostream& out,
                 std::ostream& err);

}  // namespace riskmpc

#endif  // RISKMPC_BENCH_ABLATION_RUNNER_H_
