#include "riskmpc/solvers/nlp_solver.h"

#include <cmath>
#include <cstdio>
#include <mutex>

#include "riskmpc/core/registry.h"

namespace riskmpc {
namespace {

using SolverRegistry = Registry<NlpSolver, NlpSolverOptions>;

void RegisterBuiltins() {
  static std::once_flag once;
  std::call_once(once, [] {
    // Built-in solvers register here.
  });
}

}  // namespace

bool NlpSolverOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = "NlpSolverOptions." + m;
    return false;
  };
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(max_time_seconds > 0.0)) return fail("max_time_seconds must be > 0");
  if (!(constraint_tolerance > 0.0)) {
    return fail("constraint_tolerance must be > 0");
  }
  if (trust_region != "levenberg_marquardt" && trust_region != "dogleg") {
    return fail("trust_region must be levenberg_marquardt or dogleg, got '" +
                trust_region + "'");
  }
  if (!(penalty_weight > 0.0)) return fail("penalty_weight must be > 0");
  if (!(al_initial_penalty > 0.0)) return fail("al_initial_penalty must be > 0");
  if (!(al_penalty_growth > 1.0)) return fail("al_penalty_growth must be > 1");
  if (al_max_outer_iterations < 1) {
    return fail("al_max_outer_iterations must be >= 1");
  }
  return true;
}

std::string ToString(SolverTermination t) {
  switch (t) {
    case SolverTermination::kConverged: return "CONVERGED";
    case SolverTermination::kMaxIterations: return "MAX_ITERATIONS";
    case SolverTermination::kMaxTime: return "MAX_TIME";
    case SolverTermination::kInfeasible: return "INFEASIBLE";
    case SolverTermination::kFailed: return "FAILED";
  }
  return "UNKNOWN";
}

bool FromString(const std::string& s, SolverTermination* t) {
  for (SolverTermination c :
       {SolverTermination::kConverged, SolverTermination::kMaxIterations,
        SolverTermination::kMaxTime, SolverTermination::kInfeasible,
        SolverTermination::kFailed}) {
    if (ToString(c) == s) {
      *t = c;
      return true;
    }
  }
  return false;
}

bool SolverSummary::IsUsable(double constraint_tolerance) const {
  return termination != SolverTermination::kFailed &&
         std::isfinite(cost) && max_violation <= constraint_tolerance;
}

std::string SolverSummary::BriefReport() const {
  char buf[256];
  std::snprintf(buf, sizeof(buf),
                "%s, iterations: %d (outer %d), time: %.3f ms, cost: %.6g, "
                "max violation: %.3g",
                ToString(termination).c_str(), iterations, outer_iterations,
                1e3 * time_seconds, cost, max_violation);
  return message.empty() ? std::string(buf) : std::string(buf) + ", " + message;
}

std::unique_ptr<NlpSolver> CreateNlpSolver(const std::string& name,
                                           const NlpSolverOptions& options,
                                           std::string* error) {
  RegisterBuiltins();
  if (!options.IsValid(error)) return nullptr;
  return SolverRegistry::Create(name, options, error);
}

bool RegisterNlpSolver(const std::string& name, NlpSolverFactory factory) {
  RegisterBuiltins();
  return SolverRegistry::Register(name, std::move(factory));
}

std::vector<std::string> NlpSolverNames() {
  RegisterBuiltins();
  return SolverRegistry::Names();
}

}  // namespace riskmpc
