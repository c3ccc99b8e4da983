#include "riskmpc/solvers/nlp_solver.h"

#include <cmath>
#include <cstdio>
#include <mutex>

#include "builtin_nlp_solvers.h"
#include "riskmpc/core/eigen_blocking.h"
#include "riskmpc/core/registry.h"

namespace riskmpc {
namespace {

using SolverRegistry = Registry<NlpSolver, NlpSolverOptions>;

// Eigen's product blocking fixed before main (riskmpc/core/eigen_blocking.h).
[[maybe_unused]] const bool kEigenBlockingPinned = PinEigenBlocking();

void RegisterBuiltins() {
  static std::once_flag once;
  std::call_once(once, [] {
    SolverRegistry::Register("ceres_penalty", internal::NewCeresPenaltySolver);
    SolverRegistry::Register("ceres_al", internal::NewCeresAlSolver);
    SolverRegistry::Register("sqp", internal::NewSqpSolver);
#ifdef RISKMPC_WITH_IPOPT
    SolverRegistry::Register("ipopt", internal::NewIpoptSolver);
#endif
  });
}

}  // namespace

bool NlpSolverOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = "NlpSolverOptions." + m;
    return false;
  };
  auto number = [](double v) { return std::to_string(v); };
  if (max_iterations < 1) {
    return fail("max_iterations must be >= 1, got " +
                std::to_string(max_iterations));
  }
  if (!(max_time_seconds > 0.0) || !std::isfinite(max_time_seconds)) {
    return fail("max_time_seconds must be finite and > 0, got " +
                number(max_time_seconds));
  }
  if (!(constraint_tolerance > 0.0)) {
    return fail("constraint_tolerance must be > 0, got " +
                number(constraint_tolerance));
  }
  if (!(function_tolerance >= 0.0)) {
    return fail("function_tolerance must be >= 0, got " +
                number(function_tolerance));
  }
  if (!(gradient_tolerance >= 0.0)) {
    return fail("gradient_tolerance must be >= 0, got " +
                number(gradient_tolerance));
  }
  if (!(parameter_tolerance >= 0.0)) {
    return fail("parameter_tolerance must be >= 0, got " +
                number(parameter_tolerance));
  }
  if (trust_region != "levenberg_marquardt" && trust_region != "dogleg") {
    return fail("trust_region must be levenberg_marquardt or dogleg, got '" +
                trust_region + "'");
  }
  if (linear_solver != "dense_qr" && linear_solver != "dense_normal_cholesky") {
    return fail(
        "linear_solver must be dense_qr or dense_normal_cholesky, got '" +
        linear_solver + "'");
  }
  if (ceres_line_search_interpolation != "cubic" &&
      ceres_line_search_interpolation != "quadratic" &&
      ceres_line_search_interpolation != "bisection") {
    return fail(
        "ceres_line_search_interpolation must be cubic, quadratic or "
        "bisection, got '" +
        ceres_line_search_interpolation + "'");
  }
  if (!(penalty_weight > 0.0) || !std::isfinite(penalty_weight)) {
    return fail("penalty_weight must be finite and > 0, got " +
                number(penalty_weight));
  }
  if (!(al_initial_penalty > 0.0) || !std::isfinite(al_initial_penalty)) {
    return fail("al_initial_penalty must be finite and > 0, got " +
                number(al_initial_penalty));
  }
  if (!(al_penalty_growth > 1.0) || !std::isfinite(al_penalty_growth)) {
    return fail("al_penalty_growth must be finite and > 1, got " +
                number(al_penalty_growth));
  }
  if (!(al_max_penalty >= al_initial_penalty) ||
      !std::isfinite(al_max_penalty)) {
    return fail(
        "al_max_penalty must be finite and >= al_initial_penalty, got " +
        number(al_max_penalty));
  }
  if (al_max_outer_iterations < 1) {
    return fail("al_max_outer_iterations must be >= 1, got " +
                std::to_string(al_max_outer_iterations));
  }
  if (al_max_inner_iterations < 0) {
    return fail("al_max_inner_iterations must be >= 0, got " +
                std::to_string(al_max_inner_iterations));
  }
  if (!(al_stationarity_tolerance > 0.0)) {
    return fail("al_stationarity_tolerance must be > 0, got " +
                number(al_stationarity_tolerance));
  }
  if (!(sqp_elastic_weight > 0.0) || !std::isfinite(sqp_elastic_weight)) {
    return fail("sqp_elastic_weight must be finite and > 0, got " +
                number(sqp_elastic_weight));
  }
  if (!(sqp_step_tolerance >= 0.0)) {
    return fail("sqp_step_tolerance must be >= 0, got " +
                number(sqp_step_tolerance));
  }
  if (!(sqp_stationarity_tolerance > 0.0)) {
    return fail("sqp_stationarity_tolerance must be > 0, got " +
                number(sqp_stationarity_tolerance));
  }
  if (!(sqp_decrease_tolerance >= 0.0)) {
    return fail("sqp_decrease_tolerance must be >= 0, got " +
                number(sqp_decrease_tolerance));
  }
  if (!(sqp_regularization >= 0.0) || !std::isfinite(sqp_regularization)) {
    return fail("sqp_regularization must be finite and >= 0, got " +
                number(sqp_regularization));
  }
  if (sqp_qp_solver != "dual_active_set" &&
      sqp_qp_solver != "dual_active_set_cold" &&
      sqp_qp_solver != "interior_point") {
    return fail(
        "sqp_qp_solver must be dual_active_set, dual_active_set_cold or "
        "interior_point, got '" +
        sqp_qp_solver + "'");
  }
  if (sqp_max_qp_iterations < 1) {
    return fail("sqp_max_qp_iterations must be >= 1, got " +
                std::to_string(sqp_max_qp_iterations));
  }
  if (!(ipopt_tolerance > 0.0)) {
    return fail("ipopt_tolerance must be > 0, got " + number(ipopt_tolerance));
  }
  if (ipopt_limited_memory_history < 1) {
    return fail("ipopt_limited_memory_history must be >= 1, got " +
                std::to_string(ipopt_limited_memory_history));
  }
  if (ipopt_hessian != "limited-memory" && ipopt_hessian != "gauss-newton") {
    return fail("ipopt_hessian must be limited-memory or gauss-newton, got '" +
                ipopt_hessian + "'");
  }
  return true;
}

std::string ToString(SolverTermination t) {
  switch (t) {
    case SolverTermination::kConverged:
      return "CONVERGED";
    case SolverTermination::kMaxIterations:
      return "MAX_ITERATIONS";
    case SolverTermination::kMaxTime:
      return "MAX_TIME";
    case SolverTermination::kInfeasible:
      return "INFEASIBLE";
    case SolverTermination::kFailed:
      return "FAILED";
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
  return termination != SolverTermination::kFailed && std::isfinite(cost) &&
         max_violation <= constraint_tolerance;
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
