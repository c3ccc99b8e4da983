// The solver plugin family: each solves an NlpProblem from a warm start and
// returns a Summary, the way ceres::Solve does.
//
//   riskmpc::NlpSolverOptions options;        // documented defaults
//   std::string error;
//   auto solver = riskmpc::CreateNlpSolver("ceres_al", options, &error);
//   riskmpc::SolverWarmStart warm;            // multipliers kept across solves
//   riskmpc::SolverSummary s = solver->Solve(problem, z.data(), &warm);
//   if (!s.IsUsable()) { /* apply the fallback */ }
#ifndef RISKMPC_SOLVERS_NLP_SOLVER_H_
#define RISKMPC_SOLVERS_NLP_SOLVER_H_

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "riskmpc/solvers/nlp_problem.h"

namespace riskmpc {

struct NlpSolverOptions {
  int max_iterations = 100;          // per solve (inner iterations for AL)
  double max_time_seconds = 1.0;     // wall-time cap per solve
  double constraint_tolerance = 1e-4;  // max violation counted as feasible
  double function_tolerance = 1e-8;
  double gradient_tolerance = 1e-10;
  // ceres_penalty / ceres_al: "levenberg_marquardt" or "dogleg".
  std::string trust_region = "levenberg_marquardt";
  double penalty_weight = 1e4;       // ceres_penalty: rho in rho/2 max(0,c)^2
  double al_initial_penalty = 10.0;  // ceres_al
  double al_penalty_growth = 10.0;
  int al_max_outer_iterations = 20;
  bool verbose = false;
  bool IsValid(std::string* error) const;
};

enum class SolverTermination {
  kConverged,       // optimal to tolerance and feasible
  kMaxIterations,   // iteration cap reached
  kMaxTime,         // wall-time cap reached
  kInfeasible,      // ended with violation above constraint_tolerance
  kFailed,          // evaluation or numerical failure
};
std::string ToString(SolverTermination t);
bool FromString(const std::string& s, SolverTermination* t);

struct SolverSummary {
  SolverTermination termination = SolverTermination::kFailed;
  int iterations = 0;            // total inner iterations
  int outer_iterations = 0;      // AL outer loops (1 for the others)
  double time_seconds = 0.0;
  double cost = 0.0;             // 1/2 ||r(z)||^2 at the returned z
  double max_violation = 0.0;    // max(0, max_i c_i(z))
  std::string message;
  // Feasible to tolerance, finite, and not a failure.
  bool IsUsable(double constraint_tolerance) const;
  std::string BriefReport() const;
};

// Kept between solves of a sequence of related problems (the closed loop):
// constraint multipliers and penalty for warm starts.
struct SolverWarmStart {
  Eigen::VectorXd multipliers;
  double penalty = 0.0;
};

class NlpSolver {
 public:
  virtual ~NlpSolver() = default;
  virtual std::string name() const = 0;
  // z holds the warm start on entry and the solution on exit (always finite
  // and within the bounds). warm may be null.
  virtual SolverSummary Solve(const NlpProblem& problem, double* z,
                              SolverWarmStart* warm) const = 0;
};

using NlpSolverFactory =
    std::function<std::unique_ptr<NlpSolver>(const NlpSolverOptions&)>;

// Registry by name ("ceres_penalty", "ceres_al", "ipopt" when built with
// IPOPT, and any registered by the user). Built-ins are registered on first
// use.
std::unique_ptr<NlpSolver> CreateNlpSolver(const std::string& name,
                                           const NlpSolverOptions& options,
                                           std::string* error);
bool RegisterNlpSolver(const std::string& name, NlpSolverFactory factory);
std::vector<std::string> NlpSolverNames();

}  // namespace riskmpc

#endif  // RISKMPC_SOLVERS_NLP_SOLVER_H_
