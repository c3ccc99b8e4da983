// Soak run: chains closed loops (many seeds of static_obstacle and
// intersection_left_turn, mostly vanilla-mpc with every k-th run dr-ut-mpc)
// until at least --steps control steps have run, and checks that
//   - no control is ever non-finite or outside the input limits (the
//     runner's replacement count stays 0),
//   - every fallback the controller reported is counted by the runner,
//   - resident memory (VmRSS of /proc/self/status) does not grow by more
//     than --max_growth_mb after the warm-up (--warmup_fraction of the steps).
// Prints one line per sample and a summary; exit code 0 when every check
// holds, 1 otherwise, 2 on bad flags.
//
//   build/bench/soak --steps=20000          # scripts/soak.sh
//   build/bench/soak --steps=2000 --dr_every=2 --max_growth_mb=8
//   build/bench/soak --dr_every=1 --fit_delay=5 --refit_every=50
//       # dr-ut-mpc's fits in the background (MethodSettings), every run
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "riskmpc/core/closed_loop.h"
#include "riskmpc/core/scenario.h"
#include "riskmpc/solvers/methods.h"

namespace riskmpc {
namespace {

struct SoakOptions {
  long steps = 20000;            // total control steps, at least
  int dr_every = 5;              // every k-th run uses dr-ut-mpc; 0: never
  double warmup_fraction = 0.2;  // memory baseline taken after this share
  double max_growth_mb = 16.0;   // allowed VmRSS growth after warm-up
  // dr-ut-mpc's MethodSettings::fit_delay and refit_every (the presets': 0).
  int fit_delay = 0;
  int refit_every = 0;
  std::vector<std::string> scenarios = {"static_obstacle",
                                        "intersection_left_turn"};
  int run_steps = 200;  // steps per closed loop
};

bool ParseFlags(int argc, char** argv, SoakOptions* o, std::string* error) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const size_t eq = a.find('=');
    const std::string key = a.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : a.substr(eq + 1);
    char* end = nullptr;
    auto number = [&](double lo) {
      const double v = std::strtod(value.c_str(), &end);
      if (value.empty() || *end != '\0' || !std::isfinite(v) || v < lo) {
        *error = key + ": bad value '" + value + "'";
        return std::nan("");
      }
      return v;
    };
    double v = 0.0;
    if (key == "--steps") {
      if (std::isnan(v = number(1))) return false;
      o->steps = static_cast<long>(v);
    } else if (key == "--dr_every") {
      if (std::isnan(v = number(0))) return false;
      o->dr_every = static_cast<int>(v);
    } else if (key == "--warmup_fraction") {
      if (std::isnan(v = number(0)) || v >= 1.0) {
        *error = "--warmup_fraction: must be in [0, 1), got '" + value + "'";
        return false;
      }
      o->warmup_fraction = v;
    } else if (key == "--max_growth_mb") {
      if (std::isnan(v = number(0))) return false;
      o->max_growth_mb = v;
    } else if (key == "--run_steps") {
      if (std::isnan(v = number(1))) return false;
      o->run_steps = static_cast<int>(v);
    } else if (key == "--fit_delay") {
      if (std::isnan(v = number(0))) return false;
      o->fit_delay = static_cast<int>(v);
    } else if (key == "--refit_every") {
      if (std::isnan(v = number(0))) return false;
      o->refit_every = static_cast<int>(v);
    } else {
      *error = "unknown flag '" + a + "'";
      return false;
    }
  }
  return true;
}

// VmRSS and VmHWM in kB, -1 when /proc is not available.
void ReadMemory(long* rss_kb, long* hwm_kb) {
  *rss_kb = *hwm_kb = -1;
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string key;
    long value = 0;
    s >> key >> value;
    if (key == "VmRSS:") *rss_kb = value;
    if (key == "VmHWM:") *hwm_kb = value;
  }
}

// Passes every call through and checks each control and report.
class CheckingController final : public Controller {
 public:
  explicit CheckingController(std::unique_ptr<Controller> inner)
      : inner_(std::move(inner)) {}
  std::string name() const override { return inner_->name(); }
  bool Reset(const Scenario& s, std::string* error) override {
    fallbacks_ = 0;
    return inner_->Reset(s, error);
  }
  Input Compute(const std::vector<Observation>& history,
                StageReport* report) override {
    const Input u = inner_->Compute(history, report);
    if (!u.allFinite()) ++non_finite_;
    if (report->fallback) ++fallbacks_;
    return u;
  }
  int fallbacks() const { return fallbacks_; }
  long non_finite() const { return non_finite_; }

 private:
  std::unique_ptr<Controller> inner_;
  int fallbacks_ = 0;
  long non_finite_ = 0;
};

int Soak(const SoakOptions& o) {
  std::vector<Scenario> scenarios;
  for (const std::string& name : o.scenarios) {
    std::string error;
    std::optional<Scenario> s = LoadScenario(name, &error);
    if (!s) {
      std::cerr << "soak: " << error << "\n";
      return 2;
    }
    scenarios.push_back(*s);
  }
  std::vector<std::unique_ptr<CheckingController>> controllers;
  for (const char* method : {"vanilla-mpc", "dr-ut-mpc"}) {
    MethodSpec spec;
    std::string error;
    std::unique_ptr<Controller> c;
    bool parsed = ParseMethod(method, &spec, &error);
    if (spec.learning) {
      spec.settings.fit_delay = o.fit_delay;
      spec.settings.refit_every = o.refit_every;
    }
    if (!parsed || !(c = CreateController(spec, &error))) {
      std::cerr << "soak: " << method << ": " << error << "\n";
      return 2;
    }
    // Controllers are reused across runs (Reset per run): state left over
    // from one run is exactly what a leak would be made of.
    controllers.push_back(std::make_unique<CheckingController>(std::move(c)));
  }

  long steps = 0, runs = 0, fallbacks = 0, infeasible = 0, replaced = 0;
  long non_finite = 0, uncounted = 0, collisions = 0, failed = 0;
  long baseline_kb = -1, worst_growth_kb = 0, rss_kb = 0, hwm_kb = 0;
  const long warmup_steps = static_cast<long>(o.warmup_fraction * o.steps);
  const auto t0 = std::chrono::steady_clock::now();
  std::printf("%8s %6s %-12s %-24s %5s %9s %9s %9s\n", "steps", "run", "method",
              "scenario", "fallb", "VmRSS_kB", "VmHWM_kB", "growth_kB");
  while (steps < o.steps) {
    const bool dr = o.dr_every > 0 && runs % o.dr_every == o.dr_every - 1;
    CheckingController* c = controllers[dr ? 1 : 0].get();
    const Scenario& s = scenarios[runs % scenarios.size()];
    RunOptions run;
    run.seed = static_cast<uint64_t>(runs);
    run.steps = o.run_steps;
    RunMetrics m;
    std::string error;
    if (!RunClosedLoop(s, c, run, &m, &error)) {
      std::cerr << "soak: run " << runs << " (" << c->name() << ", " << s.name
                << ", seed " << run.seed << ") failed: " << error << "\n";
      ++failed;
      ++runs;
      continue;
    }
    steps += m.steps;
    fallbacks += m.fallback_stages;
    infeasible += m.infeasible_stages;
    replaced += m.replaced_controls;
    non_finite += c->non_finite();
    collisions += m.collided ? 1 : 0;
    // The runner counts the controller's fallbacks plus its own
    // replacements; any other difference is a fallback left uncounted.
    const long diff = m.fallback_stages - c->fallbacks();
    if (diff < 0 || diff > m.replaced_controls) ++uncounted;
    ++runs;

    ReadMemory(&rss_kb, &hwm_kb);
    if (steps >= warmup_steps && baseline_kb < 0) baseline_kb = rss_kb;
    const long growth = baseline_kb < 0 ? 0 : rss_kb - baseline_kb;
    worst_growth_kb = std::max(worst_growth_kb, growth);
    if (runs % 10 == 0 || steps >= o.steps) {
      std::printf("%8ld %6ld %-12s %-24s %5d %9ld %9ld %9ld\n", steps, runs,
                  c->name().c_str(), s.name.c_str(), m.fallback_stages, rss_kb,
                  hwm_kb, growth);
      std::fflush(stdout);
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  const bool memory_ok =
      worst_growth_kb <= static_cast<long>(o.max_growth_mb * 1024.0);
  const bool ok = non_finite == 0 && replaced == 0 && uncounted == 0 &&
                  failed == 0 && memory_ok;
  std::printf(
      "soak: %ld steps in %ld runs (%.1f s, %.2f ms/step); fallback stages "
      "%ld, "
      "infeasible stages %ld, collisions %ld, failed runs %ld\n"
      "soak: non-finite controls %ld, replaced controls %ld, runs with "
      "uncounted fallbacks %ld\n"
      "soak: VmRSS %ld kB after warm-up (%ld steps), worst growth %ld kB "
      "(bound %.0f kB), VmHWM %ld kB\n"
      "soak: %s\n",
      steps, runs, seconds, 1e3 * seconds / std::max(1L, steps), fallbacks,
      infeasible, collisions, failed, non_finite, replaced, uncounted,
      baseline_kb, warmup_steps, worst_growth_kb, o.max_growth_mb * 1024.0,
      hwm_kb, ok ? "PASS" : "FAIL");
  return ok ? 0 : 1;
}

}  // namespace
}  // namespace riskmpc

int main(int argc, char** argv) {
  riskmpc::SoakOptions options;
  std::string error;
  if (!riskmpc::ParseFlags(argc, argv, &options, &error)) {
    std::cerr << "soak: " << error << "\n"
              << "usage: soak [--steps=N] [--dr_every=K] [--run_steps=N] "
                 "[--warmup_fraction=F] [--max_growth_mb=MB] [--fit_delay=D] "
                 "[--refit_every=R]\n";
    return 2;
  }
  return riskmpc::Soak(options);
}
