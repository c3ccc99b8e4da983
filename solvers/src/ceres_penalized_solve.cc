#include "ceres_penalized_solve.h"

#include <ceres/ceres.h>

#include <cmath>
#include <vector>

namespace riskmpc {
namespace internal {
namespace {

class PenalizedCostFunction final : public ceres::CostFunction {
 public:
  PenalizedCostFunction(NlpEvaluator* evaluator, double rho,
                        const Eigen::VectorXd& shift)
      : evaluator_(evaluator), sqrt_rho_(std::sqrt(rho)), shift_(shift) {
    set_num_residuals(evaluator->num_residuals() +
                      evaluator->num_constraints());
    mutable_parameter_block_sizes()->push_back(evaluator->num_variables());
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const bool want_jacobian = jacobians != nullptr && jacobians[0] != nullptr;
    const NlpEvaluator::Point* p =
        evaluator_->Evaluate(parameters[0], want_jacobian);
    if (p == nullptr) return false;  // Ceres then shrinks the trust region.
    const int n = evaluator_->num_variables();
    const int nr = evaluator_->num_residuals();
    const int nc = evaluator_->num_constraints();
    Eigen::Map<Eigen::VectorXd>(residuals, nr) = p->residuals;
    Eigen::Map<RowMajorMatrix> jacobian(want_jacobian ? jacobians[0] : nullptr,
                                        want_jacobian ? nr + nc : 0,
                                        want_jacobian ? n : 0);
    if (want_jacobian) jacobian.topRows(nr) = p->residual_jacobian;
    for (int i = 0; i < nc; ++i) {
      const double s = p->constraints[i] + shift_[i];
      // The max(0, .) kink: an inactive constraint contributes nothing.
      residuals[nr + i] = s > 0.0 ? sqrt_rho_ * s : 0.0;
      if (want_jacobian) {
        if (s > 0.0) {
          jacobian.row(nr + i) = sqrt_rho_ * p->constraint_jacobian.row(i);
        } else {
          jacobian.row(nr + i).setZero();
        }
      }
    }
    return true;
  }

 private:
  NlpEvaluator* evaluator_;
  double sqrt_rho_;
  const Eigen::VectorXd& shift_;
};

}  // namespace

PenalizedSolveResult SolvePenalized(NlpEvaluator* evaluator, double rho,
                                    const Eigen::VectorXd& shift,
                                    const NlpSolverOptions& options,
                                    int max_iterations, double max_time_seconds,
                                    double* z) {
  PenalizedSolveResult result;
  const int n = evaluator->num_variables();
  if (evaluator->num_residuals() + evaluator->num_constraints() == 0) {
    // Constant objective: any point in the box is optimal.
    result.outcome = PenalizedSolveResult::Outcome::kConverged;
    result.message = "no residuals and no constraints";
    return result;
  }
  if (evaluator->Evaluate(z, false) == nullptr) {
    // Checked here so that Ceres does not log an error for it.
    result.message = "the starting point cannot be evaluated";
    return result;
  }
  PenalizedCostFunction cost(evaluator, rho, shift);
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  problem.AddResidualBlock(&cost, nullptr, z);
  for (int i = 0; i < n; ++i) {
    if (std::isfinite(evaluator->lower()[i])) {
      problem.SetParameterLowerBound(z, i, evaluator->lower()[i]);
    }
    if (std::isfinite(evaluator->upper()[i])) {
      problem.SetParameterUpperBound(z, i, evaluator->upper()[i]);
    }
  }

  ceres::Solver::Options solver_options;
  solver_options.minimizer_type = ceres::TRUST_REGION;
  solver_options.trust_region_strategy_type = options.trust_region == "dogleg"
                                                  ? ceres::DOGLEG
                                                  : ceres::LEVENBERG_MARQUARDT;
  solver_options.linear_solver_type =
      options.linear_solver == "dense_normal_cholesky"
          ? ceres::DENSE_NORMAL_CHOLESKY
          : ceres::DENSE_QR;
  solver_options.max_num_iterations = max_iterations;
  solver_options.max_solver_time_in_seconds = max_time_seconds;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.gradient_tolerance = options.gradient_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.num_threads = 1;
  solver_options.minimizer_progress_to_stdout = options.verbose;
  solver_options.logging_type =
      options.verbose ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;

  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  // Ceres lists iteration 0 (the starting point) too.
  result.iterations =
      summary.iterations.empty() ? 0 : summary.iterations.back().iteration;
  result.message = summary.message;
  switch (summary.termination_type) {
    case ceres::CONVERGENCE:
    case ceres::USER_SUCCESS:
      result.outcome = PenalizedSolveResult::Outcome::kConverged;
      break;
    case ceres::NO_CONVERGENCE:
      // Ceres reports both caps as NO_CONVERGENCE; the iteration count
      // tells them apart.
      result.outcome = result.iterations >= max_iterations
                           ? PenalizedSolveResult::Outcome::kMaxIterations
                           : PenalizedSolveResult::Outcome::kMaxTime;
      break;
    default:
      result.outcome = PenalizedSolveResult::Outcome::kFailed;
      break;
  }
  return result;
}

}  // namespace internal
}  // namespace riskmpc
