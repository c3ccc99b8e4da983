#include "nlp_evaluator.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>

namespace riskmpc {
namespace internal {

NlpEvaluator::NlpEvaluator(const NlpProblem& problem,
                           double constraint_tolerance)
    : problem_(problem), tolerance_(constraint_tolerance) {
  n_ = problem.NumVariables();
  num_residuals_ = problem.NumResiduals();
  num_constraints_ = problem.NumConstraints();
  if (n_ > 0) {
    lower_.setConstant(n_, -std::numeric_limits<double>::infinity());
    upper_.setConstant(n_, std::numeric_limits<double>::infinity());
    problem.Bounds(lower_.data(), upper_.data());
  }
}

bool NlpEvaluator::Validate(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (n_ < 1) {
    return fail("NlpProblem.NumVariables() must be >= 1, got " +
                std::to_string(n_));
  }
  if (num_residuals_ < 0) {
    return fail("NlpProblem.NumResiduals() must be >= 0, got " +
                std::to_string(num_residuals_));
  }
  if (num_constraints_ < 0) {
    return fail("NlpProblem.NumConstraints() must be >= 0, got " +
                std::to_string(num_constraints_));
  }
  for (int i = 0; i < n_; ++i) {
    if (std::isnan(lower_[i]) || std::isnan(upper_[i]) ||
        lower_[i] > upper_[i]) {
      return fail("NlpProblem.Bounds(): lower[" + std::to_string(i) +
                  "] = " + std::to_string(lower_[i]) + " must be <= upper[" +
                  std::to_string(i) + "] = " + std::to_string(upper_[i]));
    }
  }
  return true;
}

void NlpEvaluator::Project(double* z) const {
  for (int i = 0; i < n_; ++i) {
    const double v = std::isfinite(z[i]) ? z[i] : 0.0;
    z[i] = std::min(std::max(v, lower_[i]), upper_[i]);
  }
}

bool NlpEvaluator::Better(double cost, double violation) const {
  if (!has_best_) return true;
  const bool feasible = violation <= tolerance_;
  const bool best_feasible = best_violation_ <= tolerance_;
  if (feasible != best_feasible) return feasible;
  return feasible ? cost < best_cost_ : violation < best_violation_;
}

const NlpEvaluator::Point* NlpEvaluator::Evaluate(const double* z,
                                                  bool jacobians) {
  // Exact comparison: solvers re-ask for the very same iterate.
  if (cache_valid_ && (cache_.has_jacobians || !jacobians) &&
      std::memcmp(cache_.z.data(), z, sizeof(double) * n_) == 0) {
    return &cache_;
  }
  cache_valid_ = false;
  Point& p = cache_;
  p.z = Eigen::Map<const Eigen::VectorXd>(z, n_);
  p.residuals.resize(num_residuals_);
  p.constraints.resize(num_constraints_);
  if (jacobians) {
    p.residual_jacobian.resize(num_residuals_, n_);
    p.constraint_jacobian.resize(num_constraints_, n_);
  }
  ++num_evaluations_;
  const WallTimer timer;
  const bool ok = problem_.Evaluate(
      z, p.residuals.data(), jacobians ? p.residual_jacobian.data() : nullptr,
      p.constraints.data(), jacobians ? p.constraint_jacobian.data() : nullptr);
  evaluation_seconds_ += timer.Seconds();
  if (!ok || !p.residuals.allFinite() || !p.constraints.allFinite() ||
      (jacobians && (!p.residual_jacobian.allFinite() ||
                     !p.constraint_jacobian.allFinite()))) {
    ++num_failed_evaluations_;
    return nullptr;
  }
  p.has_jacobians = jacobians;
  p.cost = 0.5 * p.residuals.squaredNorm();
  p.violation =
      num_constraints_ > 0 ? std::max(0.0, p.constraints.maxCoeff()) : 0.0;
  if (!std::isfinite(p.cost)) {
    ++num_failed_evaluations_;
    return nullptr;
  }
  cache_valid_ = true;
  // Only points inside the box may be returned to the caller.
  const bool in_box = (p.z.array() >= lower_.array()).all() &&
                      (p.z.array() <= upper_.array()).all();
  if (in_box && Better(p.cost, p.violation)) {
    has_best_ = true;
    best_z_ = p.z;
    best_cost_ = p.cost;
    best_violation_ = p.violation;
  }
  return &cache_;
}

bool FillSummaryAt(NlpEvaluator* evaluator, const double* z,
                   SolverSummary* summary) {
  const NlpEvaluator::Point* p = evaluator->Evaluate(z, false);
  if (p == nullptr) return false;
  summary->cost = p->cost;
  summary->max_violation = p->violation;
  return true;
}

double RelativeStationarity(const NlpEvaluator::Point& p,
                            const Eigen::VectorXd& lambda,
                            const Eigen::VectorXd& lower,
                            const Eigen::VectorXd& upper) {
  const Eigen::VectorXd objective_gradient =
      p.residual_jacobian.transpose() * p.residuals;
  Eigen::VectorXd g = objective_gradient;
  if (lambda.size() > 0)
    g.noalias() += p.constraint_jacobian.transpose() * lambda;
  double worst = 0.0;
  for (int i = 0; i < g.size(); ++i) {
    const bool at_lower = p.z[i] <= lower[i] && g[i] > 0.0;
    const bool at_upper = p.z[i] >= upper[i] && g[i] < 0.0;
    if (!at_lower && !at_upper) worst = std::max(worst, std::abs(g[i]));
  }
  const double scale =
      std::max(1.0, objective_gradient.lpNorm<Eigen::Infinity>());
  return worst / scale;
}

double Complementarity(const Eigen::VectorXd& c, const Eigen::VectorXd& y) {
  double worst = 0.0;
  for (int i = 0; i < c.size(); ++i) {
    worst = std::max(worst, std::min(y[i], -c[i]));
  }
  return worst;
}

Eigen::VectorXd WarmMultipliers(const SolverWarmStart* warm, int m) {
  if (warm != nullptr && warm->multipliers.size() == m &&
      warm->multipliers.allFinite()) {
    return warm->multipliers.cwiseMax(0.0);
  }
  return Eigen::VectorXd::Zero(m);
}

void FinishAt(NlpEvaluator* evaluator, const std::string& message, double* z,
              SolverSummary* summary) {
  if (!FillSummaryAt(evaluator, z, summary)) {
    FinishFailed(evaluator, "returned point cannot be evaluated", z, summary);
    return;
  }
  summary->message = message;
}

void FinishFailed(NlpEvaluator* evaluator, const std::string& message,
                  double* z, SolverSummary* summary) {
  summary->termination = SolverTermination::kFailed;
  summary->message = message;
  if (evaluator->has_best()) {
    Eigen::Map<Eigen::VectorXd>(z, evaluator->num_variables()) =
        evaluator->best_z();
  }
  evaluator->Project(z);
  if (!FillSummaryAt(evaluator, z, summary)) {
    summary->cost = std::numeric_limits<double>::infinity();
    summary->max_violation = std::numeric_limits<double>::infinity();
  }
}

SolverSummary SolveInFrame(const NlpProblem& problem,
                           double constraint_tolerance, SolverSummary summary,
                           double* z, const SolveBody& run,
                           const char* other_exception) {
  WallTimer timer;
  NlpEvaluator evaluator(problem, constraint_tolerance);
  std::string error;
  if (!evaluator.Validate(&error)) {
    summary.message = error;
    return summary;
  }
  evaluator.Project(z);
  try {
    run(&evaluator, z, &summary);
  } catch (const std::exception& e) {
    FinishFailed(&evaluator, std::string("exception: ") + e.what(), z,
                 &summary);
  } catch (...) {
    if (other_exception == nullptr) throw;
    FinishFailed(&evaluator, other_exception, z, &summary);
  }
  summary.message +=
      " (" + std::to_string(evaluator.num_evaluations()) + " evaluations)";
  summary.evaluation_time_seconds = evaluator.evaluation_seconds();
  summary.time_seconds = timer.Seconds();
  return summary;
}

}  // namespace internal
}  // namespace riskmpc
