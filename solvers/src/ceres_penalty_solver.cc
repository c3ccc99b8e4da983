// ceres_penalty: the constraints as a quadratic penalty inside one Ceres
// solve. The solution violates active constraints by O(1/rho); the summary
// reports that violation as it is.
#include <exception>
#include <memory>
#include <string>

#include "builtin_nlp_solvers.h"
#include "ceres_penalized_solve.h"
#include "nlp_evaluator.h"

namespace riskmpc {
namespace internal {
namespace {

class CeresPenaltySolver final : public NlpSolver {
 public:
  explicit CeresPenaltySolver(const NlpSolverOptions& options)
      : options_(options) {}

  std::string name() const override { return "ceres_penalty"; }

  SolverSummary Solve(const NlpProblem& problem, double* z,
                      SolverWarmStart* warm) const override {
    WallTimer timer;
    SolverSummary summary;
    summary.outer_iterations = 1;
    NlpEvaluator evaluator(problem, options_.constraint_tolerance);
    std::string error;
    if (!evaluator.Validate(&error)) {
      summary.message = error;
      return summary;  // kFailed; z is not touched: its size is unknown.
    }
    evaluator.Project(z);
    try {
      const Eigen::VectorXd shift =
          Eigen::VectorXd::Zero(evaluator.num_constraints());
      const PenalizedSolveResult inner =
          SolvePenalized(&evaluator, options_.penalty_weight, shift, options_,
                         options_.max_iterations, options_.max_time_seconds, z);
      summary.iterations = inner.iterations;
      evaluator.Project(z);
      if (inner.outcome == PenalizedSolveResult::Outcome::kFailed ||
          !FillSummaryAt(&evaluator, z, &summary)) {
        FinishFailed(&evaluator, "ceres: " + inner.message, z, &summary);
      } else {
        using Outcome = PenalizedSolveResult::Outcome;
        switch (inner.outcome) {
          case Outcome::kMaxIterations:
            summary.termination = SolverTermination::kMaxIterations;
            break;
          case Outcome::kMaxTime:
            summary.termination = SolverTermination::kMaxTime;
            break;
          default:
            summary.termination =
                summary.max_violation <= options_.constraint_tolerance
                    ? SolverTermination::kConverged
                    : SolverTermination::kInfeasible;
            break;
        }
        summary.message = "ceres: " + inner.message;
      }
    } catch (const std::exception& e) {
      FinishFailed(&evaluator, std::string("exception: ") + e.what(), z,
                   &summary);
    }
    summary.message +=
        " (" + std::to_string(evaluator.num_evaluations()) + " evaluations)";
    summary.time_seconds = timer.Seconds();
    return summary;
  }

 private:
  const NlpSolverOptions options_;
};

}  // namespace

std::unique_ptr<NlpSolver> NewCeresPenaltySolver(
    const NlpSolverOptions& options) {
  return std::make_unique<CeresPenaltySolver>(options);
}

}  // namespace internal
}  // namespace riskmpc
