// Internal to the solver plugins: evaluates an NlpProblem once per point z
// (residuals and constraints together, Jacobians only on request), caches the
// last point so that a solver asking for the cost, then the constraints, then
// the Jacobians at the same z triggers as few Evaluate calls as possible, and
// remembers the best point seen so that a failed solve can still return one.
//
//   NlpEvaluator evaluator(problem, options.constraint_tolerance);
//   const NlpEvaluator::Point* p = evaluator.Evaluate(z, /*jacobians=*/true);
//   if (p == nullptr) { /* Evaluate failed or produced NaN/Inf */ }
#ifndef RISKMPC_SOLVERS_SRC_NLP_EVALUATOR_H_
#define RISKMPC_SOLVERS_SRC_NLP_EVALUATOR_H_

#include <Eigen/Core>
#include <chrono>
#include <functional>
#include <string>

#include "riskmpc/solvers/nlp_problem.h"
#include "riskmpc/solvers/nlp_solver.h"

namespace riskmpc {
namespace internal {

using RowMajorMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Wall clock for the time caps and the summaries' time splits.
class WallTimer {
 public:
  WallTimer() : start_(std::chrono::steady_clock::now()) {}
  double Seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() -
                                         start_)
        .count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

class NlpEvaluator {
 public:
  struct Point {
    Eigen::VectorXd z;
    Eigen::VectorXd residuals;
    Eigen::VectorXd constraints;
    RowMajorMatrix residual_jacobian;
    RowMajorMatrix constraint_jacobian;
    bool has_jacobians = false;
    double cost = 0.0;       // 1/2 ||r||^2
    double violation = 0.0;  // max(0, max_i c_i)
  };

  NlpEvaluator(const NlpProblem& problem, double constraint_tolerance);

  int num_variables() const { return n_; }
  int num_residuals() const { return num_residuals_; }
  int num_constraints() const { return num_constraints_; }
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }

  // Checks the problem dimensions and bounds; false with a message naming
  // the offending field and value.
  bool Validate(std::string* error) const;

  // Returns the evaluated point, or null when Evaluate returned false or any
  // output is not finite. The pointer stays valid until the next call.
  const Point* Evaluate(const double* z, bool jacobians);

  // Clamps z into the bounds; non-finite entries become the finite point of
  // the box closest to 0.
  void Project(double* z) const;

  // Best point seen: a feasible one (violation <= tolerance) with the lowest
  // cost if any, else the one with the lowest violation.
  bool has_best() const { return has_best_; }
  const Eigen::VectorXd& best_z() const { return best_z_; }

  int num_evaluations() const { return num_evaluations_; }
  int num_failed_evaluations() const { return num_failed_evaluations_; }
  // Wall time spent in the problem's Evaluate.
  double evaluation_seconds() const { return evaluation_seconds_; }

 private:
  bool Better(double cost, double violation) const;

  const NlpProblem& problem_;
  const double tolerance_;
  int n_ = 0;
  int num_residuals_ = 0;
  int num_constraints_ = 0;
  Eigen::VectorXd lower_;
  Eigen::VectorXd upper_;
  Point cache_;
  bool cache_valid_ = false;
  bool has_best_ = false;
  Eigen::VectorXd best_z_;
  double best_cost_ = 0.0;
  double best_violation_ = 0.0;
  int num_evaluations_ = 0;
  int num_failed_evaluations_ = 0;
  double evaluation_seconds_ = 0.0;
};

// Fills the cost and violation of the summary from the point z (already in
// the bounds), evaluating if needed. False when z cannot be evaluated.
bool FillSummaryAt(NlpEvaluator* evaluator, const double* z,
                   SolverSummary* summary);

// Largest component of the projected Lagrangian gradient J^T r + C^T lambda
// at p (a component pushing against an active bound does not count),
// relative to max(1, ||J^T r||_inf): small at a KKT point. Needs p's
// Jacobians.
double RelativeStationarity(const NlpEvaluator::Point& p,
                            const Eigen::VectorXd& lambda,
                            const Eigen::VectorXd& lower,
                            const Eigen::VectorXd& upper);

// A positive multiplier needs an active constraint: max_i min(y_i, -c_i)
// (0 at a complementary pair).
double Complementarity(const Eigen::VectorXd& c, const Eigen::VectorXd& y);

// The warm start's constraint multipliers clamped to >= 0 when they fit m
// constraints and are finite, else zeros (a cold start).
Eigen::VectorXd WarmMultipliers(const SolverWarmStart* warm, int m);

// Ends a solve at z with `message`: fills cost and violation, or ends it as
// failed when z cannot be evaluated. The termination is the caller's.
void FinishAt(NlpEvaluator* evaluator, const std::string& message, double* z,
              SolverSummary* summary);

// Ends a failed solve: writes the best point seen (or the projected warm
// start, already in z) to z and fills the summary as kFailed.
void FinishFailed(NlpEvaluator* evaluator, const std::string& message,
                  double* z, SolverSummary* summary);

// The frame of a plugin's Solve around `run`, starting from `summary`:
// validates the problem (when it is invalid, returns the summary as kFailed
// with the message and leaves z alone, its size being unknown), projects z
// into the bounds, calls run(&evaluator, z, &summary), and appends the number
// of evaluations and sets the wall time. A std::exception thrown by run ends
// the solve through FinishFailed; so does any other exception when
// `other_exception` is not null (it is then the message), else that one
// propagates.
using SolveBody = std::function<void(NlpEvaluator* evaluator, double* z,
                                     SolverSummary* summary)>;
SolverSummary SolveInFrame(const NlpProblem& problem,
                           double constraint_tolerance, SolverSummary summary,
                           double* z, const SolveBody& run,
                           const char* other_exception = nullptr);

}  // namespace internal
}  // namespace riskmpc

#endif  // RISKMPC_SOLVERS_SRC_NLP_EVALUATOR_H_
