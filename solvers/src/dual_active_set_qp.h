// Internal to the sqp solver: the dual active-set method of Goldfarb and
// Idnani for a strictly convex QP with inequality constraints and box
// bounds,
//
//   min_x  1/2 x^T H x + g^T x   s.t.  A x <= b,  lo <= x <= hi.
//
// It starts at the unconstrained minimiser -H^-1 g and adds one violated
// constraint at a time, dropping an active one when its multiplier would
// turn negative. Every iterate minimises the QP over the constraints it has
// made active, so the method ends after finitely many changes, at the
// optimum or with a violated constraint that no step can fix (the QP is
// infeasible). It factors H once and updates the factors of the active set
// in O(n^2) per change (a Householder reflection to add, Givens rotations
// to drop); the interior-point QP (dense_qp.h) factors an n x n
// matrix in each of its 10 to 20 iterations. An MPC step's QP, whose
// optimum has a few tens of active constraints, is several times faster
// this way. A guess of the active set (the previous QP's) makes it
// faster still: its constraints are added first, which saves the additions
// and drops of a cold start and leads to the same optimum.
//
// There are no elastic slacks: the sqp solver uses the interior-point QP
// when this one reports the QP infeasible, when a multiplier exceeds the
// elastic weight (the elastic QP then has another solution), or when it
// fails. Before it reports success it checks the KKT conditions of its
// result to the interior-point QP's tolerance.
//
//   internal::DualActiveSetQp qp;
//   internal::DualActiveSetQp::Result r = qp.Solve(H, g, A, b, lo, hi);
//   if (r.status == internal::DualActiveSetQp::Status::kSolved) {
//     /* qp.x(), qp.multipliers() (>= 0, of A x <= b) */
//   }
//   std::vector<int> guess = qp.active_set();
//   r = qp.Solve(H, g, A, b2, lo, hi, guess);  // a nearby QP, warm-started
#ifndef RISKMPC_SOLVERS_SRC_DUAL_ACTIVE_SET_QP_H_
#define RISKMPC_SOLVERS_SRC_DUAL_ACTIVE_SET_QP_H_

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <vector>

#include "nlp_evaluator.h"

namespace riskmpc {
namespace internal {

class DualActiveSetQp {
 public:
  struct Options {
    // Changes of the active set before the solve is abandoned (cycling
    // under degeneracy); per constraint, added to a floor of 10.
    int max_changes_per_constraint = 3;
    // The result's relative KKT error must be below this to be reported:
    // stationarity and primal feasibility as dense_qp.h measures them, and
    // each active constraint's residual relative to the size of its terms.
    double tolerance = 1e-9;
  };
  enum class Status {
    kSolved,      // the optimum, KKT-checked
    kInfeasible,  // a violated constraint that no step can fix
    kFailed,      // H not positive definite, the change cap, or inaccurate
  };
  struct Result {
    Status status = Status::kFailed;
    int changes = 0;           // constraints added plus dropped
    const char* message = "";  // a static string
  };

  DualActiveSetQp() = default;
  explicit DualActiveSetQp(const Options& options) : options_(options) {}

  // H symmetric positive definite (only its lower triangle is read); lo <=
  // hi componentwise, entries may be -+infinity. The buffers keep their
  // capacity between calls.
  //
  // `first`: constraints to add before any other while they are violated,
  // in the numbering of active_set() (a warm start: the active set of a
  // similar QP, such as the previous SQP iteration's). The method may add
  // any violated constraint next and still ends at the optimum, so the
  // guess changes the path and the round-off, not the solution; a good one
  // saves the additions that a cold start makes and drops again. Indices
  // out of range are ignored.
  Result Solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& g,
               const RowMajorMatrix& A, const Eigen::VectorXd& b,
               const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
               const std::vector<int>& first = {});

  const Eigen::VectorXd& x() const { return x_; }
  // Of A x <= b; zero for the inactive rows.
  const Eigen::VectorXd& multipliers() const { return y_; }
  // The constraints active at the end of the last solve: c < m a row of A,
  // m + j the upper bound of x_j, m + n + j its lower bound.
  const std::vector<int>& active_set() const { return active_; }

 private:
  // Constraint c in the method's form n_c^T x >= b0_c: the rows of A
  // (c < m), the finite upper bounds (m <= c < m + n) and the finite lower
  // bounds (c >= m + n).
  double Slack(const RowMajorMatrix& A, const Eigen::VectorXd& b,
               const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
               int c) const;
  // d = J^T n_c.
  void ProjectNormal(const RowMajorMatrix& A, int c);
  void AddToActiveSet(int c);
  void DropFromActiveSet(int position);
  Result Check(const Eigen::MatrixXd& H, const Eigen::VectorXd& g,
               const RowMajorMatrix& A, const Eigen::VectorXd& b,
               const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
               Result result);

  Options options_;
  int n_ = 0, m_ = 0;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  // J = L^-T Q, R: the first q columns of J span H^-1/2-transformed active
  // normals, J^T N = [R; 0] with R upper triangular (Goldfarb-Idnani).
  Eigen::MatrixXd j_, r_;
  std::vector<int> active_;      // constraint of each column of R
  std::vector<char> is_active_;  // per constraint
  std::vector<char> is_first_;   // per constraint: in Solve's `first`
  // Per row of A, the length of its nonzero prefix: a receding-horizon
  // constraint on stage k involves only the first k controls.
  std::vector<int> prefix_;
  Eigen::VectorXd u_;  // multipliers of the active constraints
  Eigen::VectorXd x_, y_, d_, z_, dual_step_, slack_, row_norm_;
  Eigen::VectorXd stationarity_, hx_, aty_, householder_, reflected_;
};

}  // namespace internal
}  // namespace riskmpc

#endif  // RISKMPC_SOLVERS_SRC_DUAL_ACTIVE_SET_QP_H_
