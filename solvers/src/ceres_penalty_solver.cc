// ceres_penalty: the constraints as a quadratic penalty inside one Ceres
// solve. The solution violates active constraints by O(1/rho); the summary
// reports that violation as it is.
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
    SolverSummary summary;
    summary.outer_iterations = 1;
    return SolveInFrame(
        problem, options_.constraint_tolerance, summary, z,
        [this](NlpEvaluator* evaluator, double* z, SolverSummary* summary) {
          Run(evaluator, z, summary);
        });
  }

 private:
  void Run(NlpEvaluator* evaluator, double* z, SolverSummary* summary) const {
    const Eigen::VectorXd shift =
        Eigen::VectorXd::Zero(evaluator->num_constraints());
    const PenalizedSolveResult inner =
        SolvePenalized(evaluator, options_.penalty_weight, shift, options_,
                       options_.max_iterations, options_.max_time_seconds, z);
    summary->iterations = inner.iterations;
    summary->linear_solver_time_seconds = inner.linear_solver_seconds;
    evaluator->Project(z);
    if (inner.outcome == PenalizedSolveResult::Outcome::kFailed ||
        !FillSummaryAt(evaluator, z, summary)) {
      FinishFailed(evaluator, "ceres: " + inner.message, z, summary);
      return;
    }
    using Outcome = PenalizedSolveResult::Outcome;
    switch (inner.outcome) {
      case Outcome::kMaxIterations:
        summary->termination = SolverTermination::kMaxIterations;
        break;
      case Outcome::kMaxTime:
        summary->termination = SolverTermination::kMaxTime;
        break;
      default:
        summary->termination =
            summary->max_violation <= options_.constraint_tolerance
                ? SolverTermination::kConverged
                : SolverTermination::kInfeasible;
        break;
    }
    summary->message = "ceres: " + inner.message;
  }

  const NlpSolverOptions options_;
};

}  // namespace

std::unique_ptr<NlpSolver> NewCeresPenaltySolver(
    const NlpSolverOptions& options) {
  return std::make_unique<CeresPenaltySolver>(options);
}

}  // namespace internal
}  // namespace riskmpc
