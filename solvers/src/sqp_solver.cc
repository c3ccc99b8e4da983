// sqp: sequential quadratic programming with the Gauss-Newton Hessian, the
// scheme of real-time MPC codes such as acados. Each iteration evaluates the
// residuals, constraints and their Jacobians once, solves
//
//   min_d 1/2 ||r + J d||^2   s.t.  c + C d <= s,  s >= 0,  z + d in the box,
//
// (by default with the dual active-set QP of dual_active_set_qp.h, each QP
// warm-started from the active set of the one before, and the l1-elastic
// QP of dense_qp.h, always feasible, where that one does not apply) and
// takes the step that decreases the exact l1 merit 1/2||r||^2 + nu sum
// max(0, c_i) (Armijo backtracking, nu above the QP multipliers). One
// evaluation with Jacobians per iteration is what makes it cheap: the augmented
// Lagrangian spends many more on inner trust-region iterations. With
// max_iterations = 1 or 2 and a shifted warm start it is a real-time iteration.
#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "builtin_nlp_solvers.h"
#include "dense_qp.h"
#include "dual_active_set_qp.h"
#include "nlp_evaluator.h"
#include "qp_util.h"

namespace riskmpc {
namespace internal {
namespace {

// Armijo sufficient-decrease fraction and the number of step halvings.
constexpr double kArmijo = 1e-4;
// Few: in the loop a stage whose step keeps failing is better ended (the
// next stage re-linearises) than ground down in tiny steps.
constexpr int kMaxBacktracks = 5;

double PositivePartSum(const Eigen::VectorXd& c) {
  return c.size() > 0 ? c.cwiseMax(0.0).sum() : 0.0;
}

class SqpSolver final : public NlpSolver {
 public:
  explicit SqpSolver(const NlpSolverOptions& options) : options_(options) {}

  std::string name() const override { return "sqp"; }

  SolverSummary Solve(const NlpProblem& problem, double* z,
                      SolverWarmStart* warm) const override {
    return SolveInFrame(
        problem, options_.constraint_tolerance, SolverSummary(), z,
        [&](NlpEvaluator* evaluator, double* z, SolverSummary* summary) {
          WallTimer timer;
          Eigen::VectorXd lambda =
              WarmMultipliers(warm, evaluator->num_constraints());
          double nu = 0.0;
          if (warm != nullptr && std::isfinite(warm->penalty) &&
              warm->penalty > 0.0) {
            nu = warm->penalty;
          }
          Run(evaluator, z, &lambda, &nu, summary, timer);
          summary->outer_iterations = summary->iterations > 0 ? 1 : 0;
          if (warm != nullptr &&
              summary->termination != SolverTermination::kFailed) {
            warm->multipliers = lambda;
            warm->penalty = nu;
          }
        });
  }

 private:
  void Run(NlpEvaluator* evaluator, double* z_ptr, Eigen::VectorXd* lambda,
           double* nu, SolverSummary* summary, const WallTimer& timer) const {
    const int n = evaluator->num_variables();
    const double tol = options_.constraint_tolerance;
    Eigen::Map<Eigen::VectorXd> z(z_ptr, n);
    DenseQp::Options qp_options;
    qp_options.max_iterations = options_.sqp_max_qp_iterations;
    DenseQp qp(qp_options);
    DualActiveSetQp active_set_qp;
    const bool active_set = options_.sqp_qp_solver != "interior_point";
    const bool warm_qp = options_.sqp_qp_solver == "dual_active_set";
    // The constraints the next dual active-set QP tries first: those of the
    // QP it solved last (the second-order correction's QP differs from its
    // iteration's only in b, the next iteration's little from this one's).
    std::vector<int> warm_active;
    Eigen::MatrixXd H(n, n);
    Eigen::VectorXd gradient, trial(n), lo(n), hi(n);
    RowMajorMatrix C;
    Eigen::VectorXd c;
    // The QPs are the solver's linear algebra (its time split).
    summary->linear_solver_time_seconds = 0.0;
    // The step and multipliers of the QP solved last, in the buffers of the
    // solver that solved it.
    struct QpStep {
      bool ok = false;
      const char* message = "";
      const Eigen::VectorXd* x = nullptr;
      const Eigen::VectorXd* y = nullptr;
    };
    auto solve_qp = [&](const Eigen::VectorXd& b, double elastic) {
      const WallTimer qp_timer;
      lo = evaluator->lower() - z;
      hi = evaluator->upper() - z;
      QpStep step;
      if (active_set) {
        // Its solution is the elastic QP's when every multiplier is below
        // the elastic weight (the slacks are then zero).
        const DualActiveSetQp::Result r =
            active_set_qp.Solve(H, gradient, C, b, lo, hi, warm_active);
        const Eigen::VectorXd& y = active_set_qp.multipliers();
        if (r.status == DualActiveSetQp::Status::kSolved &&
            (y.size() == 0 || y.maxCoeff() <= elastic)) {
          step = {true, r.message, &active_set_qp.x(), &y};
          if (warm_qp) warm_active = active_set_qp.active_set();
        }
      }
      if (!step.ok) {
        const DenseQp::Result r = qp.Solve(H, gradient, C, b, lo, hi, elastic);
        step = {r.ok, r.message, &qp.x(), &qp.multipliers()};
      }
      summary->linear_solver_time_seconds += qp_timer.Seconds();
      return step;
    };

    if (warm_qp) {
      // The first QP's guess: the constraints with positive warm-start
      // multipliers (the previous control step's, in the same numbering)
      // and the bounds the warm start sits on. A cold start adds and drops
      // about twice as many constraints on an MPC step's first QP.
      const int m = static_cast<int>(lambda->size());
      for (int c = 0; c < m; ++c) {
        if ((*lambda)[c] > 0.0) warm_active.push_back(c);
      }
      for (int j = 0; j < n; ++j) {
        if (z[j] >= evaluator->upper()[j]) warm_active.push_back(m + j);
        if (z[j] <= evaluator->lower()[j]) warm_active.push_back(m + n + j);
      }
    }
    const NlpEvaluator::Point* p = evaluator->Evaluate(z_ptr, true);
    if (p == nullptr) {
      FinishFailed(evaluator, "the starting point cannot be evaluated", z_ptr,
                   summary);
      return;
    }
    for (int iteration = 0;; ++iteration) {
      // Gauss-Newton model and linearised constraints at z.
      H.setZero();
      H.selfadjointView<Eigen::Lower>().rankUpdate(
          p->residual_jacobian.transpose());
      const double shift = options_.sqp_regularization *
                           std::max(1.0, H.diagonal().cwiseAbs().maxCoeff());
      H.diagonal().array() += shift;
      gradient.noalias() = p->residual_jacobian.transpose() * p->residuals;
      c = p->constraints;
      C = p->constraint_jacobian;
      const double cost = p->cost;
      const double violation = p->violation;
      if (iteration >= options_.max_iterations ||
          timer.Seconds() >= options_.max_time_seconds) {
        const bool kkt = violation <= tol &&
                         Complementarity(c, *lambda) <= tol &&
                         RelativeStationarity(*p, *lambda, evaluator->lower(),
                                              evaluator->upper()) <=
                             options_.sqp_stationarity_tolerance;
        summary->termination = kkt ? SolverTermination::kConverged
                               : iteration >= options_.max_iterations
                                   ? SolverTermination::kMaxIterations
                                   : SolverTermination::kMaxTime;
        FinishAt(evaluator,
                 iteration >= options_.max_iterations
                     ? "max_iterations reached"
                     : "max_time_seconds reached",
                 z_ptr, summary);
        return;
      }
      const double elastic =
          std::max(options_.sqp_elastic_weight,
                   10.0 * (lambda->size() > 0 ? lambda->maxCoeff() : 0.0));
      const QpStep qp_result = solve_qp(-c, elastic);
      if (!qp_result.ok) {
        summary->termination = violation > tol
                                   ? SolverTermination::kInfeasible
                                   : SolverTermination::kMaxIterations;
        FinishAt(evaluator, qp_result.message, z_ptr, summary);
        return;
      }
      // Copies: a second-order correction re-uses the QP's buffers.
      const Eigen::VectorXd d = *qp_result.x;
      const Eigen::VectorXd y = *qp_result.y;

      // Converged: feasible, and the QP step or the KKT residual vanishes.
      const double step = InfNorm(d);
      if (violation <= tol && (step <= options_.sqp_step_tolerance ||
                               (Complementarity(c, y) <= tol &&
                                RelativeStationarity(*p, y, evaluator->lower(),
                                                     evaluator->upper()) <=
                                    options_.sqp_stationarity_tolerance))) {
        *lambda = y;
        summary->termination = SolverTermination::kConverged;
        FinishAt(evaluator, "converged", z_ptr, summary);
        return;
      }

      // l1 merit: nu above the multipliers makes the QP step a descent
      // direction; it never decreases within a solve.
      const double y_max = y.size() > 0 ? y.maxCoeff() : 0.0;
      *nu = std::max(*nu, 1.1 * y_max + 1e-8);
      const double merit = cost + *nu * PositivePartSum(c);
      Eigen::VectorXd linearised = c;
      if (c.size() > 0) linearised.noalias() += C * d;
      const double slope =
          std::min(gradient.dot(d) +
                       *nu * (PositivePartSum(linearised) - PositivePartSum(c)),
                   0.0);
      // Converged in value: feasible and the model promises no relative
      // decrease worth another iteration (the Gauss-Newton tail is linear).
      if (violation <= tol &&
          -slope <= options_.sqp_decrease_tolerance * (1.0 + cost)) {
        *lambda = y;
        summary->termination = SolverTermination::kConverged;
        FinishAt(evaluator, "converged (predicted decrease)", z_ptr, summary);
        return;
      }
      double alpha = 1.0;
      bool accepted = false;
      double best_merit = merit;
      Eigen::VectorXd best_trial;
      double best_alpha = 0.0;
      // The full step is usually accepted: evaluating it with Jacobians
      // saves the re-evaluation at the accepted point.
      auto try_point = [&](const Eigen::VectorXd& point, double a) {
        const NlpEvaluator::Point* q =
            evaluator->Evaluate(point.data(), a == 1.0);
        if (q == nullptr) return false;
        const double trial_merit =
            q->cost + *nu * PositivePartSum(q->constraints);
        if (trial_merit < best_merit) {
          best_merit = trial_merit;
          best_trial = point;
          best_alpha = a;
        }
        return trial_merit <= merit + kArmijo * a * slope;
      };
      for (int k = 0; k <= kMaxBacktracks; ++k, alpha *= 0.5) {
        trial = z + alpha * d;
        evaluator->Project(trial.data());
        if (try_point(trial, alpha)) {
          accepted = true;
          break;
        }
        if (k == 0 && c.size() > 0) {
          // Second-order correction: the constraint curvature that the
          // Gauss-Newton model ignores (sqrt of a loss variance, say) can
          // make every multiple of d increase the merit; re-solving with
          // the constraint values at z + d bends the step back onto them.
          const NlpEvaluator::Point* q =
              evaluator->Evaluate(trial.data(), false);
          if (q != nullptr) {
            const Eigen::VectorXd corrected_b = C * d - q->constraints;
            const QpStep corrected = solve_qp(corrected_b, elastic);
            if (corrected.ok) {
              Eigen::VectorXd soc = z + *corrected.x;
              evaluator->Project(soc.data());
              if (try_point(soc, 1.0)) {
                trial = soc;
                accepted = true;
                break;
              }
            }
          }
        }
      }
      if (!accepted && best_alpha > 0.0) {
        // No sufficient decrease, but a decrease: take it rather than stop.
        trial = best_trial;
        alpha = best_alpha;
        accepted = true;
      }
      if (!accepted) {
        summary->termination = violation > tol
                                   ? SolverTermination::kInfeasible
                                   : SolverTermination::kMaxIterations;
        FinishAt(evaluator,
                 "line search found no decrease of the merit function", z_ptr,
                 summary);
        return;
      }
      z = trial;
      *lambda += alpha * (y - *lambda);
      summary->iterations = iteration + 1;
      p = evaluator->Evaluate(z_ptr, true);
      if (p == nullptr) {
        FinishFailed(evaluator, "accepted point cannot be re-evaluated", z_ptr,
                     summary);
        return;
      }
    }
  }

  const NlpSolverOptions options_;
};

}  // namespace

std::unique_ptr<NlpSolver> NewSqpSolver(const NlpSolverOptions& options) {
  return std::make_unique<SqpSolver>(options);
}

}  // namespace internal
}  // namespace riskmpc
