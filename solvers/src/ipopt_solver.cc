// ipopt: the interior-point reference solver with exact constraints
// c(z) <= 0 (g_l = -2e19 means "no lower bound", g_u = 0).
//
// The Hessian of the Lagrangian would need second derivatives of every
// constraint, which NlpProblem does not provide, so it is approximated by
// L-BFGS (hessian_approximation = limited-memory). Alternatively the
// Gauss-Newton matrix J^T J of the objective can stand in for it; it ignores
// constraint curvature and is exact only for linear residuals and
// constraints.
//
// IPOPT 3.11 has no wall-time option (max_wall_time came with 3.14): the wall
// clock is checked in intermediate_callback, which stops the solve
// (User_Requested_Stop) once max_time_seconds has passed; max_cpu_time is set
// as well.
#include <IpIpoptApplication.hpp>
#include <IpIpoptData.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <IpTimingStatistics.hpp>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <string>

#include "builtin_nlp_solvers.h"
#include "nlp_evaluator.h"

namespace riskmpc {
namespace internal {
namespace {

using Ipopt::Index;
using Ipopt::Number;

// IPOPT reads bounds beyond +-1e19 (nlp_lower/upper_bound_inf) as absent.
constexpr double kIpoptInfinity = 2e19;

std::string ToString(Ipopt::ApplicationReturnStatus status) {
  switch (status) {
    case Ipopt::Solve_Succeeded:
      return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level:
      return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected:
      return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates:
      return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop:
      return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found:
      return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed:
      return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation:
      return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded:
      return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition:
      return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option:
      return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected:
      return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception:
      return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown:
      return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory:
      return "Insufficient_Memory";
    case Ipopt::Internal_Error:
      return "Internal_Error";
  }
  return "unknown IPOPT status " + std::to_string(static_cast<int>(status));
}

// The TNLP view of an NlpProblem. All evaluations go through the evaluator,
// so f, grad f, g and the Jacobian at one x cost at most two Evaluate calls
// (one without and one with Jacobians).
class IpoptAdapter final : public Ipopt::TNLP {
 public:
  IpoptAdapter(NlpEvaluator* evaluator, const double* z0,
               const SolverWarmStart* warm, bool gauss_newton,
               double max_time_seconds)
      : evaluator_(evaluator),
        z0_(z0),
        warm_(warm),
        gauss_newton_(gauss_newton),
        max_time_seconds_(max_time_seconds) {
    const int n = evaluator->num_variables();
    solution_ = Eigen::Map<const Eigen::VectorXd>(z0, n);
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = evaluator_->num_variables();
    m = evaluator_->num_constraints();
    nnz_jac_g = n * m;
    nnz_h_lag = gauss_newton_ ? n * (n + 1) / 2 : 0;
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = std::max(evaluator_->lower()[i], -kIpoptInfinity);
      x_u[i] = std::min(evaluator_->upper()[i], kIpoptInfinity);
    }
    for (Index j = 0; j < m; ++j) {
      g_l[j] = -kIpoptInfinity;
      g_u[j] = 0.0;
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z,
                          Number* z_L, Number* z_U, Index m, bool init_lambda,
                          Number* lambda) override {
    if (init_x) std::copy(z0_, z0_ + n, x);
    // Only asked for with warm_start_init_point = yes, which the solver sets
    // only when warm_ holds multipliers of the right sizes.
    if (init_z) {
      for (Index i = 0; i < n; ++i) {
        z_L[i] = warm_->lower_bound_multipliers[i];
        z_U[i] = warm_->upper_bound_multipliers[i];
      }
    }
    if (init_lambda) {
      for (Index j = 0; j < m; ++j) lambda[j] = warm_->multipliers[j];
    }
    return true;
  }

  bool eval_f(Index n, const Number* x, bool new_x, Number& f) override {
    const NlpEvaluator::Point* p = evaluator_->Evaluate(x, false);
    if (p == nullptr) return false;
    f = p->cost;
    return true;
  }

  bool eval_grad_f(Index n, const Number* x, bool new_x,
                   Number* grad_f) override {
    const NlpEvaluator::Point* p = evaluator_->Evaluate(x, true);
    if (p == nullptr) return false;
    Eigen::Map<Eigen::VectorXd>(grad_f, n) =
        p->residual_jacobian.transpose() * p->residuals;
    return true;
  }

  bool eval_g(Index n, const Number* x, bool new_x, Index m,
              Number* g) override {
    const NlpEvaluator::Point* p = evaluator_->Evaluate(x, false);
    if (p == nullptr) return false;
    Eigen::Map<Eigen::VectorXd>(g, m) = p->constraints;
    return true;
  }

  bool eval_jac_g(Index n, const Number* x, bool new_x, Index m, Index nele_jac,
                  Index* iRow, Index* jCol, Number* values) override {
    if (values == nullptr) {
      // Dense, row-major: the order the values are written in below.
      for (Index j = 0; j < m; ++j) {
        for (Index i = 0; i < n; ++i) {
          iRow[j * n + i] = j;
          jCol[j * n + i] = i;
        }
      }
      return true;
    }
    const NlpEvaluator::Point* p = evaluator_->Evaluate(x, true);
    if (p == nullptr) return false;
    std::copy(p->constraint_jacobian.data(),
              p->constraint_jacobian.data() + static_cast<size_t>(n) * m,
              values);
    return true;
  }

  bool eval_h(Index n, const Number* x, bool new_x, Number obj_factor, Index m,
              const Number* lambda, bool new_lambda, Index nele_hess,
              Index* iRow, Index* jCol, Number* values) override {
    if (!gauss_newton_) return false;
    if (values == nullptr) {
      Index k = 0;
      for (Index r = 0; r < n; ++r) {
        for (Index c = 0; c <= r; ++c, ++k) {
          iRow[k] = r;
          jCol[k] = c;
        }
      }
      return true;
    }
    const NlpEvaluator::Point* p = evaluator_->Evaluate(x, true);
    if (p == nullptr) return false;
    const Eigen::MatrixXd h =
        obj_factor * p->residual_jacobian.transpose() * p->residual_jacobian;
    Index k = 0;
    for (Index r = 0; r < n; ++r) {
      for (Index c = 0; c <= r; ++c, ++k) values[k] = h(r, c);
    }
    return true;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode mode, Index iter,
                             Number obj_value, Number inf_pr, Number inf_du,
                             Number mu, Number d_norm,
                             Number regularization_size, Number alpha_du,
                             Number alpha_pr, Index ls_trials,
                             const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override {
    if (timer_.Seconds() > max_time_seconds_) {
      timed_out_ = true;
      return false;
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x,
                         const Number* z_L, const Number* z_U, Index m,
                         const Number* g, const Number* lambda,
                         Number obj_value, const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities* ip_cq) override {
    if (x == nullptr) return;
    solution_ = Eigen::Map<const Eigen::VectorXd>(x, n);
    if (z_L != nullptr && z_U != nullptr) {
      lower_multipliers_ = Eigen::Map<const Eigen::VectorXd>(z_L, n);
      upper_multipliers_ = Eigen::Map<const Eigen::VectorXd>(z_U, n);
    }
    if (lambda != nullptr) {
      multipliers_ = Eigen::Map<const Eigen::VectorXd>(lambda, m);
    }
    has_solution_ = true;
  }

  bool has_solution() const { return has_solution_; }
  bool timed_out() const { return timed_out_; }
  const Eigen::VectorXd& solution() const { return solution_; }
  const Eigen::VectorXd& multipliers() const { return multipliers_; }
  const Eigen::VectorXd& lower_multipliers() const {
    return lower_multipliers_;
  }
  const Eigen::VectorXd& upper_multipliers() const {
    return upper_multipliers_;
  }

 private:
  NlpEvaluator* evaluator_;
  const double* z0_;
  const SolverWarmStart* warm_;
  const bool gauss_newton_;
  const double max_time_seconds_;
  WallTimer timer_;
  bool timed_out_ = false;
  bool has_solution_ = false;
  Eigen::VectorXd solution_;
  Eigen::VectorXd multipliers_;
  Eigen::VectorXd lower_multipliers_;
  Eigen::VectorXd upper_multipliers_;
};

class IpoptSolver final : public NlpSolver {
 public:
  explicit IpoptSolver(const NlpSolverOptions& options) : options_(options) {}

  std::string name() const override { return "ipopt"; }

  SolverSummary Solve(const NlpProblem& problem, double* z,
                      SolverWarmStart* warm) const override {
    SolverSummary summary;
    summary.outer_iterations = 1;
    return SolveInFrame(
        problem, options_.constraint_tolerance, summary, z,
        [this, warm](NlpEvaluator* evaluator, double* z,
                     SolverSummary* summary) {
          Run(evaluator, z, warm, summary);
        },
        "IPOPT threw a non-standard exception");
  }

 private:
  void Run(NlpEvaluator* evaluator, double* z, SolverWarmStart* warm,
           SolverSummary* summary) const {
    const int n = evaluator->num_variables();
    const int m = evaluator->num_constraints();
    const bool warm_start = warm != nullptr && warm->multipliers.size() == m &&
                            warm->multipliers.allFinite() &&
                            warm->lower_bound_multipliers.size() == n &&
                            warm->lower_bound_multipliers.allFinite() &&
                            warm->upper_bound_multipliers.size() == n &&
                            warm->upper_bound_multipliers.allFinite();

    // IPOPT 3.11's linear solver (MUMPS, Fortran) keeps global state, and
    // two solves at once in one process crash (ablation --jobs=2). Solves
    // are serialised; other threads' work (propagation in other plugins,
    // the simulation) still runs in parallel.
    static std::mutex ipopt_mutex;
    std::lock_guard<std::mutex> lock(ipopt_mutex);
    // No console journal: nothing is printed, whatever print_level says.
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app =
        new Ipopt::IpoptApplication(/*create_console_out=*/options_.verbose);
    Ipopt::SmartPtr<Ipopt::OptionsList> o = app->Options();
    o->SetIntegerValue("print_level", options_.verbose ? 5 : 0);
    o->SetStringValue("sb", "yes");
    if (options_.verbose) o->SetStringValue("print_timing_statistics", "yes");
    o->SetIntegerValue("max_iter", options_.max_iterations);
    o->SetNumericValue("max_cpu_time", options_.max_time_seconds);
    o->SetNumericValue("tol", options_.ipopt_tolerance);
    o->SetNumericValue("constr_viol_tol", options_.constraint_tolerance);
    o->SetStringValue(
        "hessian_approximation",
        options_.ipopt_hessian == "gauss-newton" ? "exact" : "limited-memory");
    o->SetIntegerValue("limited_memory_max_history",
                       options_.ipopt_limited_memory_history);
    if (warm_start) {
      // Start close to the previous central path rather than re-centering.
      o->SetStringValue("warm_start_init_point", "yes");
      o->SetNumericValue("warm_start_bound_push", 1e-6);
      o->SetNumericValue("warm_start_slack_bound_push", 1e-6);
      o->SetNumericValue("warm_start_mult_bound_push", 1e-6);
      o->SetNumericValue("mu_init", 1e-4);
    }
    // "" skips reading an ipopt.opt from the working directory.
    Ipopt::ApplicationReturnStatus status = app->Initialize("");
    if (status != Ipopt::Solve_Succeeded) {
      FinishFailed(evaluator, "IPOPT initialization: " + ToString(status), z,
                   summary);
      return;
    }
    Ipopt::SmartPtr<IpoptAdapter> adapter = new IpoptAdapter(
        evaluator, z, warm_start ? warm : nullptr,
        options_.ipopt_hessian == "gauss-newton", options_.max_time_seconds);
    status = app->OptimizeTNLP(Ipopt::GetRawPtr(adapter));
    Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics();
    if (Ipopt::IsValid(stats)) summary->iterations = stats->IterationCount();
    // IPOPT's own linear algebra: the solves of its primal-dual system
    // (factorisations, back solves, iterative refinement), wall time.
    Ipopt::SmartPtr<Ipopt::IpoptData> data = app->IpoptDataObject();
    if (Ipopt::IsValid(data)) {
      summary->linear_solver_time_seconds =
          data->TimingStats().PDSystemSolverTotal().TotalWallclockTime();
    }
    summary->message = "ipopt: " + ToString(status);

    if (adapter->has_solution() && adapter->solution().allFinite()) {
      Eigen::Map<Eigen::VectorXd>(z, n) = adapter->solution();
    }
    evaluator->Project(z);  // IPOPT relaxes the bounds by ~1e-8.
    if (!FillSummaryAt(evaluator, z, summary)) {
      FinishFailed(evaluator, summary->message + ", solution not evaluable", z,
                   summary);
      return;
    }
    const bool feasible =
        summary->max_violation <= options_.constraint_tolerance;
    switch (status) {
      case Ipopt::Solve_Succeeded:
      case Ipopt::Solved_To_Acceptable_Level:
      case Ipopt::Feasible_Point_Found:
        summary->termination = feasible ? SolverTermination::kConverged
                                        : SolverTermination::kInfeasible;
        break;
      case Ipopt::Infeasible_Problem_Detected:
        summary->termination = SolverTermination::kInfeasible;
        break;
      case Ipopt::Restoration_Failed:
        // Restoration minimizes the violation; failing it with a violated
        // point means no feasible point was found.
        summary->termination = feasible ? SolverTermination::kFailed
                                        : SolverTermination::kInfeasible;
        break;
      case Ipopt::Maximum_Iterations_Exceeded:
        summary->termination = SolverTermination::kMaxIterations;
        break;
      case Ipopt::Maximum_CpuTime_Exceeded:
        summary->termination = SolverTermination::kMaxTime;
        break;
      case Ipopt::User_Requested_Stop:
        summary->termination = adapter->timed_out()
                                   ? SolverTermination::kMaxTime
                                   : SolverTermination::kFailed;
        break;
      default:
        FinishFailed(evaluator, summary->message, z, summary);
        return;
    }
    if (warm != nullptr && adapter->has_solution() &&
        adapter->multipliers().size() == m &&
        adapter->multipliers().allFinite()) {
      warm->multipliers = adapter->multipliers();
      warm->lower_bound_multipliers = adapter->lower_multipliers();
      warm->upper_bound_multipliers = adapter->upper_multipliers();
    }
  }

  const NlpSolverOptions options_;
};

}  // namespace

std::unique_ptr<NlpSolver> NewIpoptSolver(const NlpSolverOptions& options) {
  return std::make_unique<IpoptSolver>(options);
}

}  // namespace internal
}  // namespace riskmpc
