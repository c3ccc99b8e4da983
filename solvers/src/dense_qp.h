// Internal to the sqp solver: a dense convex QP with elastic inequality
// constraints and box bounds,
//
//   min_{x, s}  1/2 x^T H x + g^T x + w 1^T s
//   s.t.        A x - s <= b,   s >= 0,   lo <= x <= hi,
//
// solved by a primal-dual interior-point method (Mehrotra predictor-
// corrector) from an infeasible start. The elastic slacks s make every
// instance feasible: when the linearised constraints of an SQP step have no
// solution inside the box, the QP minimises their l1 violation instead of
// failing, and for w above the largest multiplier s = 0 whenever A x <= b is
// attainable (exact penalty). Each iteration eliminates the slacks and the
// bound duals and factors one n x n matrix H + A^T S A + W_box, so the cost
// is that of the x-space problem; n and m are those of a receding-horizon
// MPC (tens to a few hundred). The sqp solver uses it where the dual
// active-set QP (dual_active_set_qp.h) does not apply, and alone with
// sqp_qp_solver = "interior_point".
//
//   internal::DenseQp qp;
//   internal::DenseQp::Result r = qp.Solve(H, g, A, b, lo, hi, 1e4);
//   if (r.ok) { /* qp.x(), qp.multipliers() (>= 0, of A x - s <= b) */ }
#ifndef RISKMPC_SOLVERS_SRC_DENSE_QP_H_
#define RISKMPC_SOLVERS_SRC_DENSE_QP_H_

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <string>
#include <vector>

#include "nlp_evaluator.h"

namespace riskmpc {
namespace internal {

class DenseQp {
 public:
  struct Options {
    int max_iterations = 60;
    // Relative tolerance on the KKT residuals and the complementarity gap.
    double tolerance = 1e-9;
    // At the iteration cap or a numerical breakdown, the best iterate is
    // returned as usable if its relative KKT error is below this.
    double acceptable_tolerance = 1e-6;
  };
  struct Result {
    bool ok = false;
    int iterations = 0;
    const char* message = "";  // a static string: a solve allocates nothing
  };

  DenseQp() = default;
  explicit DenseQp(const Options& options) : options_(options) {}

  // H must be symmetric positive definite (only its lower triangle is read);
  // lo <= hi componentwise, entries may be -+infinity. Works in place in the
  // object's buffers, which keep their capacity between calls: a solve of
  // the sizes of the one before allocates nothing (test
  // DenseQp.AllocatesNothingOnceItsBuffersHaveTheirSizes).
  Result Solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& g,
               const RowMajorMatrix& A, const Eigen::VectorXd& b,
               const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
               double elastic_weight);

  const Eigen::VectorXd& x() const { return x_; }
  const Eigen::VectorXd& slacks() const { return s_; }  // elastic s >= 0
  const Eigen::VectorXd& multipliers() const { return y1_; }

 private:
  // One Newton solve of the eliminated system for the given complementarity
  // right-hand sides; fills the d* directions.
  void Direction(const RowMajorMatrix& A, const Eigen::VectorXd& rc1,
                 const Eigen::VectorXd& rc2, const Eigen::VectorXd& rcu,
                 const Eigen::VectorXd& rcl);
  double MaxStep() const;
  Result Best(double best_error, Result result);

  Options options_;
  // Primal x, elastic s, constraint slack t1 = b - A x + s, box slacks.
  Eigen::VectorXd x_, s_, t1_, tu_, tl_;
  // Duals of A x - s <= b, of s >= 0 and of the finite bounds.
  Eigen::VectorXd y1_, y2_, zu_, zl_;
  std::vector<int> upper_, lower_;  // indices of finite bounds
  // Residuals of the current iterate.
  Eigen::VectorXd rx_, rs_, r1_, ru_, rl_;
  // Eliminated-system data and the directions.
  Eigen::VectorXd w1_, w2_, d_, sdiag_, wu_, wl_;
  Eigen::MatrixXd m_;
  // The rows of A sorted by the length of their nonzero prefix, in up to
  // kGroups groups with the widest prefix of each: a receding-horizon
  // constraint on stage k involves only the first k controls, so a group's
  // update of A^T S A touches only a leading block.
  static constexpr int kGroups = 4;
  std::vector<int> order_;
  std::vector<int> group_end_, group_width_;
  RowMajorMatrix sorted_a_, scaled_a_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::VectorXd best_x_, best_s_, best_y1_;
  Eigen::VectorXd dx_, ds_, dt1_, dy1_, dy2_, dtu_, dzu_, dtl_, dzl_;
  // Scratch of Solve and Direction, members so that they keep their
  // capacity: A x at the start, the length of each row's nonzero prefix,
  // the complementarity right-hand sides, H x and A^T y1 for the dual
  // residual's scale, and the eliminated system's vectors.
  Eigen::VectorXd ax_, rc1_, rc2_, rcu_, rcl_, hx_, aty_;
  std::vector<int> prefix_, prefix_start_;
  Eigen::VectorXd p1_, q1_, e1_, rhs_, adx_;
};

}  // namespace internal
}  // namespace riskmpc

#endif  // RISKMPC_SOLVERS_SRC_DENSE_QP_H_
