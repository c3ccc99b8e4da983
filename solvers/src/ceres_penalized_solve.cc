#include "ceres_penalized_solve.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

namespace riskmpc {
namespace internal {
namespace {

// The penalized residuals as a function of the free variables y = z(free);
// the held ones keep their values in `full`. Held bounds are not a Ceres
// manifold: Ceres multiplies every Jacobian by a manifold's dense n x n_free
// plus-Jacobian in its naive small-matrix product (O(R n^2)), which was 28 %
// of a K = 60 solve; selecting the columns here is O(R n).
class PenalizedCostFunction final : public ceres::CostFunction {
 public:
  PenalizedCostFunction(NlpEvaluator* evaluator, double rho,
                        const Eigen::VectorXd& shift,
                        const std::vector<int>& free, Eigen::VectorXd* full)
      : evaluator_(evaluator),
        sqrt_rho_(std::sqrt(rho)),
        shift_(shift),
        free_(free),
        all_free_(static_cast<int>(free.size()) == evaluator->num_variables()),
        full_(full) {
    set_num_residuals(evaluator->num_residuals() +
                      evaluator->num_constraints());
    mutable_parameter_block_sizes()->push_back(static_cast<int>(free.size()));
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const bool want_jacobian = jacobians != nullptr && jacobians[0] != nullptr;
    const int nf = static_cast<int>(free_.size());
    const double* z = parameters[0];
    if (!all_free_) {
      for (int j = 0; j < nf; ++j) (*full_)[free_[j]] = parameters[0][j];
      z = full_->data();
    }
    const NlpEvaluator::Point* p = evaluator_->Evaluate(z, want_jacobian);
    if (p == nullptr) return false;  // Ceres then shrinks the trust region.
    const int nr = evaluator_->num_residuals();
    const int nc = evaluator_->num_constraints();
    Eigen::Map<Eigen::VectorXd>(residuals, nr) = p->residuals;
    Eigen::Map<RowMajorMatrix> jacobian(want_jacobian ? jacobians[0] : nullptr,
                                        want_jacobian ? nr + nc : 0,
                                        want_jacobian ? nf : 0);
    if (want_jacobian) {
      if (all_free_) {
        jacobian.topRows(nr) = p->residual_jacobian;
      } else {
        for (int r = 0; r < nr; ++r) {
          FreeColumns(p->residual_jacobian.row(r).data(), 1.0, jacobian, r);
        }
      }
    }
    for (int i = 0; i < nc; ++i) {
      const double s = p->constraints[i] + shift_[i];
      // The max(0, .) kink: an inactive constraint contributes nothing.
      residuals[nr + i] = s > 0.0 ? sqrt_rho_ * s : 0.0;
      if (want_jacobian) {
        if (s <= 0.0) {
          jacobian.row(nr + i).setZero();
        } else if (all_free_) {
          jacobian.row(nr + i) = sqrt_rho_ * p->constraint_jacobian.row(i);
        } else {
          FreeColumns(p->constraint_jacobian.row(i).data(), sqrt_rho_, jacobian,
                      nr + i);
        }
      }
    }
    return true;
  }

 private:
  // Row `row` of the Jacobian in the free variables: scale times the free
  // entries of a full row. A loop, not an indexed view: Eigen's view of
  // the std::vector of indices copies it, an allocation per row.
  void FreeColumns(const double* full_row, double scale,
                   Eigen::Map<RowMajorMatrix>& jacobian, int row) const {
    const int nf = static_cast<int>(free_.size());
    double* out = &jacobian(row, 0);
    // scale * x is x itself for scale 1, so the residual rows are copies.
    for (int j = 0; j < nf; ++j) out[j] = scale * full_row[free_[j]];
  }

  NlpEvaluator* evaluator_;
  double sqrt_rho_;
  const Eigen::VectorXd& shift_;
  const std::vector<int>& free_;
  const bool all_free_;
  Eigen::VectorXd* full_;
};

// Relative inward gradient above which a held bound is released.
constexpr double kReleaseTolerance = 1e-6;

// Gradient of 1/2||r||^2 + rho/2 sum max(0, c + shift)^2 at a point.
Eigen::VectorXd PenalizedGradient(const NlpEvaluator::Point& p, double rho,
                                  const Eigen::VectorXd& shift) {
  Eigen::VectorXd g = p.residual_jacobian.transpose() * p.residuals;
  for (int i = 0; i < p.constraints.size(); ++i) {
    const double s = p.constraints[i] + shift[i];
    if (s > 0.0) g += rho * s * p.constraint_jacobian.row(i).transpose();
  }
  return g;
}

// Ends a pass when the active set should change. Ceres clamps each
// trust-region step to the box; a variable pushed against a bound that is not
// held constant makes the steps crawl (trust-region ratios ~0.1, the radius
// shrinking for dozens of iterations). So a pass stops as soon as a free
// variable lands on a bound, or when a free variable sits on a bound through
// kCrawlSteps poor steps; the next pass holds such variables constant.
class ActiveSetCallback final : public ceres::IterationCallback {
 public:
  static constexpr int kCrawlSteps = 3;

  // y: the free variables (Ceres' parameter block, updated every
  // iteration), with their bounds.
  ActiveSetCallback(const double* y, const Eigen::VectorXd& lower,
                    const Eigen::VectorXd& upper)
      : y_(y), lower_(lower), upper_(upper) {
    const int n = lower.size();
    at_bound_.resize(n);
    for (int i = 0; i < n; ++i) at_bound_[i] = AtBound(i);
  }

  ceres::CallbackReturnType operator()(
      const ceres::IterationSummary& summary) override {
    if (summary.iteration == 0 || !summary.step_is_successful) {
      return ceres::SOLVER_CONTINUE;
    }
    bool free_on_bound = false;
    for (int i = 0; i < static_cast<int>(at_bound_.size()); ++i) {
      if (!AtBound(i)) continue;
      if (!at_bound_[i]) {
        stopped_ = true;
        return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
      }
      free_on_bound = true;
    }
    crawl_ = free_on_bound && summary.relative_decrease < 0.25 ? crawl_ + 1 : 0;
    if (crawl_ >= kCrawlSteps) {
      stopped_ = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }

  // True when the pass was ended by this callback.
  bool stopped() const { return stopped_; }

 private:
  bool AtBound(int i) const { return y_[i] <= lower_[i] || y_[i] >= upper_[i]; }
  const double* y_;
  const Eigen::VectorXd& lower_;
  const Eigen::VectorXd& upper_;
  std::vector<bool> at_bound_;
  int crawl_ = 0;
  bool stopped_ = false;
};

// The active bounds for the next pass: variables on a bound whose gradient
// pushes out of the box and, after a pass stopped by the callback, every
// variable on a bound (the step pushed it there; if the gradient disagrees
// it is released again by the following pass).
std::vector<int> ActiveBounds(const double* z, const Eigen::VectorXd& g,
                              const Eigen::VectorXd& lower,
                              const Eigen::VectorXd& upper,
                              bool all_on_bounds) {
  std::vector<int> active;
  for (int i = 0; i < g.size(); ++i) {
    const bool on_lower = z[i] <= lower[i];
    const bool on_upper = z[i] >= upper[i];
    if ((on_lower && (all_on_bounds || g[i] > 0.0)) ||
        (on_upper && (all_on_bounds || g[i] < 0.0))) {
      active.push_back(i);
    }
  }
  return active;
}

// A held variable whose gradient now points into the box: holding it is no
// longer optimal.
bool HeldBoundReleases(const double* z, const Eigen::VectorXd& g,
                       const Eigen::VectorXd& lower,
                       const Eigen::VectorXd& upper,
                       const std::vector<int>& held) {
  const double scale = std::max(1.0, g.lpNorm<Eigen::Infinity>());
  for (int i : held) {
    const double inward = z[i] <= lower[i] ? -g[i] : g[i];
    if (inward > kReleaseTolerance * scale) return true;
  }
  return false;
}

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
  const Eigen::VectorXd& lower = evaluator->lower();
  const Eigen::VectorXd& upper = evaluator->upper();
  WallTimer timer;
  // Free variables of the current pass, their values and bounds, and the
  // full point with the held variables at their values.
  std::vector<int> free;
  Eigen::VectorXd y, y_lower, y_upper;
  Eigen::VectorXd full;

  ceres::Solver::Options solver_options;
  solver_options.minimizer_type = ceres::TRUST_REGION;
  solver_options.trust_region_strategy_type = options.trust_region == "dogleg"
                                                  ? ceres::DOGLEG
                                                  : ceres::LEVENBERG_MARQUARDT;
  solver_options.linear_solver_type =
      options.linear_solver == "dense_normal_cholesky"
          ? ceres::DENSE_NORMAL_CHOLESKY
          : ceres::DENSE_QR;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.gradient_tolerance = options.gradient_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.num_threads = 1;
  solver_options.minimizer_progress_to_stdout = options.verbose;
  solver_options.logging_type =
      options.verbose ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  solver_options.update_state_every_iteration = true;
  solver_options.line_search_interpolation_type =
      options.ceres_line_search_interpolation == "quadratic" ? ceres::QUADRATIC
      : options.ceres_line_search_interpolation == "bisection"
          ? ceres::BISECTION
          : ceres::CUBIC;
  // Ceres skips its projected line search when this is 0.
  if (!options.ceres_line_search) {
    solver_options.max_num_line_search_step_size_iterations = 0;
  }

  // Active-set passes: each pass is one Ceres solve with the active bounds
  // held constant; a pass ends at convergence or when a new bound is hit.
  // Every variable can enter and leave the active set; 2n + 2 passes bound
  // the cycling, the iteration and time budgets bound the work.
  const int max_passes = 2 * n + 2;
  bool stopped_by_callback = false;
  bool last_pass_converged = false;
  for (int pass = 0; pass < max_passes; ++pass) {
    const NlpEvaluator::Point* p = evaluator->Evaluate(z, true);
    if (p == nullptr) {
      result.outcome = PenalizedSolveResult::Outcome::kFailed;
      result.message = pass == 0 ? "the starting point cannot be evaluated"
                                 : "the iterate cannot be evaluated";
      return result;
    }
    const std::vector<int> active =
        ActiveBounds(z, PenalizedGradient(*p, rho, shift), lower, upper,
                     stopped_by_callback);
    if (static_cast<int>(active.size()) == n) {
      result.outcome = PenalizedSolveResult::Outcome::kConverged;
      result.message = "all variables on active bounds";
      return result;
    }
    const int iterations_left = max_iterations - result.iterations;
    const double time_left = max_time_seconds - timer.Seconds();
    if (iterations_left <= 0 || time_left <= 0.0) {
      result.outcome = iterations_left <= 0
                           ? PenalizedSolveResult::Outcome::kMaxIterations
                           : PenalizedSolveResult::Outcome::kMaxTime;
      result.message = iterations_left <= 0
                           ? "iteration cap reached between active-set passes"
                           : "time cap reached between active-set passes";
      return result;
    }

    free.clear();
    for (int i = 0, a = 0; i < n; ++i) {
      if (a < static_cast<int>(active.size()) && active[a] == i) {
        ++a;
      } else {
        free.push_back(i);
      }
    }
    const int nf = static_cast<int>(free.size());
    full = Eigen::Map<const Eigen::VectorXd>(z, n);
    y = full(free);
    y_lower = lower(free);
    y_upper = upper(free);
    PenalizedCostFunction cost(evaluator, rho, shift, free, &full);
    ceres::Problem::Options problem_options;
    problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    problem.AddResidualBlock(&cost, nullptr, y.data());
    for (int j = 0; j < nf; ++j) {
      if (std::isfinite(y_lower[j])) {
        problem.SetParameterLowerBound(y.data(), j, y_lower[j]);
      }
      if (std::isfinite(y_upper[j])) {
        problem.SetParameterUpperBound(y.data(), j, y_upper[j]);
      }
    }
    ActiveSetCallback callback(y.data(), y_lower, y_upper);
    solver_options.callbacks = {&callback};
    solver_options.max_num_iterations = iterations_left;
    solver_options.max_solver_time_in_seconds = time_left;

    ceres::Solver::Summary summary;
    ceres::Solve(solver_options, &problem, &summary);
    for (int j = 0; j < nf; ++j) z[free[j]] = y[j];
    // Ceres lists iteration 0 (the starting point) too.
    result.iterations +=
        summary.iterations.empty() ? 0 : summary.iterations.back().iteration;
    result.linear_solver_seconds += summary.linear_solver_time_in_seconds;
    result.message = summary.message;
    stopped_by_callback = callback.stopped();
    last_pass_converged = false;
    switch (summary.termination_type) {
      case ceres::CONVERGENCE:
      case ceres::USER_SUCCESS: {
        if (stopped_by_callback) break;  // Next pass, new active set.
        last_pass_converged = true;
        // Converged with these bounds held; done unless one should be let go.
        const NlpEvaluator::Point* q = evaluator->Evaluate(z, true);
        if (q != nullptr &&
            HeldBoundReleases(z, PenalizedGradient(*q, rho, shift), lower,
                              upper, active)) {
          break;
        }
        result.outcome = PenalizedSolveResult::Outcome::kConverged;
        return result;
      }
      case ceres::NO_CONVERGENCE:
        // Ceres reports both caps as NO_CONVERGENCE; the iteration count
        // tells them apart.
        result.outcome = result.iterations >= max_iterations
                             ? PenalizedSolveResult::Outcome::kMaxIterations
                             : PenalizedSolveResult::Outcome::kMaxTime;
        return result;
      default:
        result.outcome = PenalizedSolveResult::Outcome::kFailed;
        return result;
    }
  }
  if (last_pass_converged) {
    result.outcome = PenalizedSolveResult::Outcome::kConverged;
    return result;
  }
  result.outcome = PenalizedSolveResult::Outcome::kMaxIterations;
  result.message = "active-set passes exhausted";
  return result;
}

}  // namespace internal
}  // namespace riskmpc
