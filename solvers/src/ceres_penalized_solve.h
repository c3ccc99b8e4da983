// Internal to ceres_penalty and ceres_al: one Ceres trust-region solve of
//
//   min_z 1/2 ||r(z)||^2 + rho/2 sum_i max(0, c_i(z) + shift_i)^2
//   s.t.  lower <= z <= upper
//
// in active-set passes, each with one parameter block (the variables not
// held on a bound) and one dynamically sized cost function whose residuals
// are [r(z); sqrt(rho) max(0, c(z) + shift)]. shift = 0 is the quadratic
// penalty; shift = lambda / rho is the augmented Lagrangian.
//
//   PenalizedSolveResult result = SolvePenalized(&evaluator, rho, shift,
//                                                options, 50, 0.1, z);
#ifndef RISKMPC_SOLVERS_SRC_CERES_PENALIZED_SOLVE_H_
#define RISKMPC_SOLVERS_SRC_CERES_PENALIZED_SOLVE_H_

#include <Eigen/Core>
#include <string>

#include "nlp_evaluator.h"
#include "riskmpc/solvers/nlp_solver.h"

namespace riskmpc {
namespace internal {

struct PenalizedSolveResult {
  enum class Outcome { kConverged, kMaxIterations, kMaxTime, kFailed };
  Outcome outcome = Outcome::kFailed;
  int iterations = 0;  // successful + unsuccessful trust-region steps
  double linear_solver_seconds = 0.0;  // Ceres' linear solver, all passes
  std::string message;
};

// z must be within the bounds on entry; it holds Ceres' solution on exit.
PenalizedSolveResult SolvePenalized(NlpEvaluator* evaluator, double rho,
                                    const Eigen::VectorXd& shift,
                                    const NlpSolverOptions& options,
                                    int max_iterations, double max_time_seconds,
                                    double* z);

}  // namespace internal
}  // namespace riskmpc

#endif  // RISKMPC_SOLVERS_SRC_CERES_PENALIZED_SOLVE_H_
