// ceres_al: an augmented-Lagrangian outer loop for c(z) <= 0 around the
// Ceres solve of ceres_penalty. Each outer iteration minimizes
//
//   1/2 ||r(z)||^2 + rho/2 sum_i max(0, c_i(z) + lambda_i / rho)^2
//
// over the box, then updates lambda_i <- max(0, lambda_i + rho c_i(z)) and
// grows rho when the violation did not drop by a quarter. Unlike the pure
// penalty, rho can stay moderate: the multipliers carry the active
// constraints to exact feasibility.
#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <string>

#include "builtin_nlp_solvers.h"
#include "ceres_penalized_solve.h"
#include "nlp_evaluator.h"

namespace riskmpc {
namespace internal {
namespace {

// A violation that falls by less than this factor counts as slow progress.
constexpr double kSufficientDecrease = 0.25;
// Outer iterations at the largest penalty without any progress after which
// the problem is declared (locally) infeasible.
constexpr int kMaxStalledOuterIterations = 3;

class CeresAlSolver final : public NlpSolver {
 public:
  explicit CeresAlSolver(const NlpSolverOptions& options) : options_(options) {}

  std::string name() const override { return "ceres_al"; }

  SolverSummary Solve(const NlpProblem& problem, double* z,
                      SolverWarmStart* warm) const override {
    return SolveInFrame(
        problem, options_.constraint_tolerance, SolverSummary(), z,
        [&](NlpEvaluator* evaluator, double* z, SolverSummary* summary) {
          WallTimer timer;
          Eigen::VectorXd lambda =
              WarmMultipliers(warm, evaluator->num_constraints());
          double rho = options_.al_initial_penalty;
          if (warm != nullptr && std::isfinite(warm->penalty) &&
              warm->penalty > 0.0) {
            rho = std::min(std::max(warm->penalty, options_.al_initial_penalty),
                           options_.al_max_penalty);
          }
          Run(evaluator, z, &lambda, &rho, summary, timer);
          if (warm != nullptr &&
              summary->termination != SolverTermination::kFailed) {
            warm->multipliers = lambda;
            warm->penalty = rho;
          }
        });
  }

 private:
  void Run(NlpEvaluator* evaluator, double* z, Eigen::VectorXd* lambda,
           double* rho, SolverSummary* summary, const WallTimer& timer) const {
    const double tol = options_.constraint_tolerance;
    double previous_violation = std::numeric_limits<double>::infinity();
    int stalled = 0;
    summary->linear_solver_time_seconds = 0.0;
    for (int outer = 0; outer < options_.al_max_outer_iterations; ++outer) {
      const int iterations_left = options_.max_iterations - summary->iterations;
      const double time_left = options_.max_time_seconds - timer.Seconds();
      if (iterations_left <= 0 || time_left <= 0.0) {
        summary->termination = iterations_left <= 0
                                   ? SolverTermination::kMaxIterations
                                   : SolverTermination::kMaxTime;
        FinishAt(
            evaluator,
            "cap reached before outer iteration " + std::to_string(outer + 1),
            z, summary);
        return;
      }
      const Eigen::VectorXd shift = *lambda / *rho;
      // Inexact inner solves: a few iterations, then a multiplier update.
      // The multipliers converge while the inner problem is still being
      // solved, which is what a warm-started closed loop needs.
      const int inner_cap =
          options_.al_max_inner_iterations > 0
              ? std::min(iterations_left, options_.al_max_inner_iterations)
              : iterations_left;
      const PenalizedSolveResult inner = SolvePenalized(
          evaluator, *rho, shift, options_, inner_cap, time_left, z);
      summary->iterations += inner.iterations;
      summary->linear_solver_time_seconds += inner.linear_solver_seconds;
      summary->outer_iterations = outer + 1;
      evaluator->Project(z);
      const NlpEvaluator::Point* p =
          inner.outcome == PenalizedSolveResult::Outcome::kFailed
              ? nullptr
              : evaluator->Evaluate(z, false);
      if (p == nullptr) {
        FinishFailed(evaluator, "ceres: " + inner.message, z, summary);
        return;
      }
      const double violation = p->violation;
      const Eigen::VectorXd next_lambda =
          (*lambda + *rho * p->constraints).cwiseMax(0.0);
      const double complementarity =
          Complementarity(p->constraints, next_lambda);
      *lambda = next_lambda;
      const bool overall_cap_hit =
          summary->iterations >= options_.max_iterations ||
          timer.Seconds() >= options_.max_time_seconds;
      if (inner.outcome == PenalizedSolveResult::Outcome::kMaxTime ||
          (inner.outcome == PenalizedSolveResult::Outcome::kMaxIterations &&
           overall_cap_hit)) {
        // The inner solve hit an overall cap.
        summary->termination =
            inner.outcome == PenalizedSolveResult::Outcome::kMaxIterations
                ? SolverTermination::kMaxIterations
                : SolverTermination::kMaxTime;
        FinishAt(evaluator, "ceres: " + inner.message, z, summary);
        return;
      }
      if (violation <= tol && complementarity <= tol &&
          Stationary(evaluator, z, next_lambda)) {
        summary->termination = SolverTermination::kConverged;
        FinishAt(evaluator, "ceres: " + inner.message, z, summary);
        return;
      }
      if (violation > kSufficientDecrease * previous_violation) {
        if (*rho >= options_.al_max_penalty &&
            violation > (1.0 - 1e-3) * previous_violation) {
          ++stalled;
        }
        *rho = std::min(*rho * options_.al_penalty_growth,
                        options_.al_max_penalty);
      } else {
        stalled = 0;
      }
      if (violation > tol && stalled >= kMaxStalledOuterIterations) {
        summary->termination = SolverTermination::kInfeasible;
        FinishAt(evaluator, "violation stalled at the maximal penalty", z,
                 summary);
        return;
      }
      previous_violation = violation;
    }
    summary->termination = SolverTermination::kMaxIterations;
    FinishAt(evaluator, "al_max_outer_iterations reached", z, summary);
    if (summary->termination != SolverTermination::kFailed) {
      summary->termination = summary->max_violation > tol
                                 ? SolverTermination::kInfeasible
                                 : SolverTermination::kMaxIterations;
    }
  }

  // Projected gradient of the Lagrangian 1/2||r||^2 + lambda^T c (a component
  // pushing against an active bound does not count), small relative to the
  // objective gradient. Ceres' relative function tolerance alone can stop a
  // slow inner solve short of a KKT point.
  bool Stationary(NlpEvaluator* evaluator, const double* z,
                  const Eigen::VectorXd& lambda) const {
    const NlpEvaluator::Point* p = evaluator->Evaluate(z, true);
    return p != nullptr && RelativeStationarity(*p, lambda, evaluator->lower(),
                                                evaluator->upper()) <=
                               options_.al_stationarity_tolerance;
  }

  const NlpSolverOptions options_;
};

}  // namespace

std::unique_ptr<NlpSolver> NewCeresAlSolver(const NlpSolverOptions& options) {
  return std::make_unique<CeresAlSolver>(options);
}

}  // namespace internal
}  // namespace riskmpc
