// The solver plugin family: each solves an NlpProblem from a warm start and
// returns a Summary, the way ceres::Solve does. Built-ins: "ceres_penalty"
// (quadratic penalty in one Ceres solve), "ceres_al" (augmented Lagrangian
// around Ceres), "sqp" (Gauss-Newton SQP with a dual active-set QP; a
// real-time iteration at max_iterations = 1 or 2) and "ipopt" (interior
// point, when built with IPOPT); see
// docs/solvers.md.
//
//   riskmpc::NlpSolverOptions options;        // documented defaults
//   std::string error;
//   auto solver = riskmpc::CreateNlpSolver("ceres_al", options, &error);
//   riskmpc::SolverWarmStart warm;            // multipliers kept across solves
//   riskmpc::SolverSummary s = solver->Solve(problem, z.data(), &warm);
//   if (!s.IsUsable(options.constraint_tolerance)) { /* the fallback */ }
#ifndef RISKMPC_SOLVERS_NLP_SOLVER_H_
#define RISKMPC_SOLVERS_NLP_SOLVER_H_

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "riskmpc/solvers/nlp_problem.h"

namespace riskmpc {

// Options shared by all solver plugins; each plugin reads the fields that
// apply to it and ignores the others.
struct NlpSolverOptions {
  // Per solve: for ceres_al the total over all inner Ceres solves.
  int max_iterations = 100;
  // Wall-time cap per solve (for ceres_al over the whole outer loop).
  double max_time_seconds = 1.0;
  // Max violation max_i c_i(z) counted as feasible.
  double constraint_tolerance = 1e-4;
  // Ceres function/gradient tolerances (see ceres::Solver::Options).
  double function_tolerance = 1e-8;
  double gradient_tolerance = 1e-10;
  double parameter_tolerance = 1e-8;
  // ceres_penalty / ceres_al: "levenberg_marquardt" or "dogleg".
  std::string trust_region = "levenberg_marquardt";
  // ceres_penalty / ceres_al: "dense_qr" or "dense_normal_cholesky". The
  // normal equations take less time and square the condition number; they
  // give other iterates, so the presets keep the QR
  // (docs/performance_notes.md measures both in closed loop).
  std::string linear_solver = "dense_qr";
  // ceres_penalty / ceres_al: Ceres' projected Armijo line search after
  // every trust-region step of the bounded problem. It evaluates the
  // Jacobian at each candidate, accepted or not; off, a DR-UT-MPC control
  // step took about half the time on a benchmark segment, but in closed
  // loop its solves ended above the acceptance more often and its cost
  // rose 2.3 times (docs/performance.md), so it is on by default.
  bool ceres_line_search = true;
  // ceres_penalty / ceres_al: how that line search picks its next step after
  // a failed Armijo test: "cubic" (Ceres' default; it needs the gradient, so
  // the Jacobian, at every candidate), "quadratic" or "bisection" (values
  // only: a candidate's Jacobian is computed only if the trust region accepts
  // it). A different interpolation gives different iterates; the presets keep
  // "cubic" (docs/performance_notes.md measures the others in closed loop).
  std::string ceres_line_search_interpolation = "cubic";
  double penalty_weight = 1e4;       // ceres_penalty: rho in rho/2 max(0,c)^2
  double al_initial_penalty = 10.0;  // ceres_al: rho of a cold start
  double al_penalty_growth = 10.0;   // ceres_al: rho *= growth on slow progress
  double al_max_penalty = 1e10;      // ceres_al: rho never grows beyond this
  int al_max_outer_iterations = 20;  // ceres_al: multiplier updates per solve
  // ceres_al: iterations of one inner solve before the multipliers are
  // updated (inexact inner solves, for real-time iterations); 0: each inner
  // solve runs to convergence. The overall cap is max_iterations.
  int al_max_inner_iterations = 0;
  // ceres_al: converged also needs the projected Lagrangian gradient below
  // this times max(1, ||J^T r||_inf).
  double al_stationarity_tolerance = 1e-3;
  // sqp: weight of the l1 elastic slacks of each QP; raised to 10x the
  // largest warm-start multiplier. Above the optimal multipliers the QP step
  // is the exact one whenever the linearised constraints can be met.
  double sqp_elastic_weight = 1e4;
  // sqp: converged when feasible and the QP step is below this (inf-norm),
  double sqp_step_tolerance = 1e-8;
  // sqp: or when the projected Lagrangian gradient is below this times
  // max(1, ||J^T r||_inf) with complementarity to constraint_tolerance.
  double sqp_stationarity_tolerance = 1e-6;
  // sqp: or when feasible and the predicted merit decrease of the next step
  // is below this times (1 + cost).
  double sqp_decrease_tolerance = 1e-10;
  // sqp: J^T J + this * max(1, max diag) I keeps the QP strictly convex.
  double sqp_regularization = 1e-10;
  // sqp: the QP solver. "dual_active_set": the Goldfarb-Idnani method,
  // exact and several times faster on an MPC step's QP, with the
  // interior-point QP as its fallback where the linearised constraints
  // cannot be met, a multiplier exceeds the elastic weight, or it fails;
  // each QP first tries the constraints active in the one before (the
  // first QP of a solve: those with positive warm-start multipliers and
  // the bounds the warm start is on), which changes the path to the
  // optimum, not the optimum. "dual_active_set_cold": the same method,
  // every QP from the unconstrained minimiser (the versions before the
  // warm start). "interior_point": the elastic interior-point QP alone
  // (the versions before the dual active set; docs/solvers.md).
  std::string sqp_qp_solver = "dual_active_set";
  // sqp: interior-point iterations per QP.
  int sqp_max_qp_iterations = 60;
  // ipopt: the "tol" option (scaled NLP error at convergence).
  double ipopt_tolerance = 1e-8;
  // ipopt: "gauss-newton" (J^T J of the objective, no constraint
  // curvature) or "limited-memory" (L-BFGS of the Lagrangian Hessian).
  // Gauss-Newton is the default: on the 30-stage MPC, warm-started, it took
  // 10 ms per solve against 238 ms for L-BFGS, whose memory starts empty at
  // every solve (docs/solvers.md).
  std::string ipopt_hessian = "gauss-newton";
  // ipopt: L-BFGS pairs kept (IPOPT's own default is 6; 20 took 7x fewer
  // iterations on the 30-stage obstacle MPC).
  int ipopt_limited_memory_history = 20;
  bool verbose = false;  // solver progress to stdout
  bool IsValid(std::string* error) const;
};

enum class SolverTermination {
  kConverged,      // optimal to tolerance and feasible
  kMaxIterations,  // iteration cap reached
  kMaxTime,        // wall-time cap reached
  kInfeasible,     // ended with violation above constraint_tolerance
  kFailed,         // evaluation or numerical failure
};
std::string ToString(SolverTermination t);
bool FromString(const std::string& s, SolverTermination* t);

struct SolverSummary {
  SolverTermination termination = SolverTermination::kFailed;
  int iterations = 0;        // total inner iterations
  int outer_iterations = 0;  // AL outer loops (1 for the others)
  double time_seconds = 0.0;
  // Where time_seconds went (wall time): in the problem's Evaluate, and in
  // the solver's own linear algebra (the linear solver of Ceres' trust-
  // region steps; the sqp's QPs; the solves of IPOPT's primal-dual system).
  // -1: not reported (a solve that failed before it started). The rest is
  // the solver's other work (line searches, Hessians, copies).
  double evaluation_time_seconds = 0.0;
  double linear_solver_time_seconds = -1.0;
  double cost = 0.0;           // 1/2 ||r(z)||^2 at the returned z
  double max_violation = 0.0;  // max(0, max_i c_i(z))
  std::string message;
  // Feasible to tolerance, finite, and not a failure.
  bool IsUsable(double constraint_tolerance) const;
  std::string BriefReport() const;
};

// Kept between solves of a sequence of related problems (the closed loop):
// constraint multipliers (lambda_i >= 0 in L = 1/2||r||^2 + lambda^T c, the
// same convention for ceres_al and ipopt) and the AL penalty. ipopt also keeps
// the bound multipliers. Empty or wrongly sized vectors mean a cold start.
struct SolverWarmStart {
  Eigen::VectorXd multipliers;
  double penalty = 0.0;
  Eigen::VectorXd lower_bound_multipliers;  // ipopt only
  Eigen::VectorXd upper_bound_multipliers;  // ipopt only
};

class NlpSolver {
 public:
  virtual ~NlpSolver() = default;
  virtual std::string name() const = 0;
  // z holds the warm start on entry and the solution on exit (always finite
  // and within the bounds). warm may be null.
  virtual SolverSummary Solve(const NlpProblem& problem, double* z,
                              SolverWarmStart* warm) const = 0;
};

using NlpSolverFactory =
    std::function<std::unique_ptr<NlpSolver>(const NlpSolverOptions&)>;

// Registry by name ("ceres_penalty", "ceres_al", "ipopt" when built with
// IPOPT, and any registered by the user). Built-ins are registered on first
// use.
std::unique_ptr<NlpSolver> CreateNlpSolver(const std::string& name,
                                           const NlpSolverOptions& options,
                                           std::string* error);
bool RegisterNlpSolver(const std::string& name, NlpSolverFactory factory);
std::vector<std::string> NlpSolverNames();

}  // namespace riskmpc

#endif  // RISKMPC_SOLVERS_NLP_SOLVER_H_
