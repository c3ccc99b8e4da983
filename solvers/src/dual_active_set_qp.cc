#include "dual_active_set_qp.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "qp_util.h"

namespace riskmpc {
namespace internal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A constraint counts as violated below -kViolation times its scale, so
// that the round-off of one just made active does not select it again.
constexpr double kViolation = 1e-12;
// A new normal whose part outside the span of the active ones is below
// this fraction of its length counts as dependent on them.
constexpr double kDependent = 1e-12;

constexpr char kSolved[] = "dual active-set QP: solved";
constexpr char kInfeasibleMessage[] =
    "dual active-set QP: a violated constraint cannot be met (infeasible)";
constexpr char kNotPositiveDefinite[] =
    "dual active-set QP: H is not positive definite";
constexpr char kChangeCap[] =
    "dual active-set QP: active-set change cap reached";
constexpr char kInaccurate[] =
    "dual active-set QP: the result misses the KKT tolerance";
constexpr char kNonFinite[] = "dual active-set QP: non-finite iterate";

// Rotates columns (or rows) a and b of a matrix by (c, s): a' = c a + s b,
// b' = -s a + c b.
template <typename Vec>
void Rotate(double c, double s, Vec&& a, Vec&& b) {
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    const double ai = a[i], bi = b[i];
    a[i] = c * ai + s * bi;
    b[i] = -s * ai + c * bi;
  }
}

}  // namespace

double DualActiveSetQp::Slack(const RowMajorMatrix& A, const Eigen::VectorXd& b,
                              const Eigen::VectorXd& lo,
                              const Eigen::VectorXd& hi, int c) const {
  if (c < m_) {
    const int w = prefix_[c];
    return b[c] - A.row(c).head(w).dot(x_.head(w));
  }
  if (c < m_ + n_) return hi[c - m_] - x_[c - m_];
  return x_[c - m_ - n_] - lo[c - m_ - n_];
}

void DualActiveSetQp::ProjectNormal(const RowMajorMatrix& A, int c) {
  // The normals: -a_c for a row of A, -e_j for an upper bound, e_j for a
  // lower one.
  if (c < m_) {
    const int w = prefix_[c];
    for (int k = 0; k < n_; ++k) {
      d_[k] = -j_.col(k).head(w).dot(A.row(c).head(w).transpose());
    }
  } else if (c < m_ + n_) {
    d_ = -j_.row(c - m_).transpose();
  } else {
    d_ = j_.row(c - m_ - n_).transpose();
  }
}

void DualActiveSetQp::AddToActiveSet(int c) {
  const int q = static_cast<int>(active_.size());
  // Reflect the trailing columns of J so that d = J^T n_c has no part
  // beyond entry q: the new normal then adds one column to R. One
  // Householder reflection, J2 <- J2 (I - beta v v^T), costs 4 n (n - q),
  // a sweep of Givens rotations 6 n (n - q).
  const int tail = n_ - q;
  if (tail > 1) {
    auto d2 = d_.tail(tail);
    const double norm = d2.norm();
    if (norm > 0.0) {
      const double alpha = d2[0] >= 0.0 ? -norm : norm;
      // v in a buffer of size n: a vector resized at every addition would
      // allocate.
      auto v = householder_.head(tail);
      v = d2;
      v[0] -= alpha;
      const double vv = v.squaredNorm();
      if (vv > 0.0) {
        auto j2 = j_.rightCols(tail);
        reflected_.noalias() = j2 * v;
        reflected_ *= 2.0 / vv;  // scaled here: a scaled operand allocates
        j2.noalias() -= reflected_ * v.transpose();
      }
      d2.setZero();
      d2[0] = alpha;
    }
  }
  r_.col(q).head(q + 1) = d_.head(q + 1);
  active_.push_back(c);
  is_active_[c] = 1;
}

void DualActiveSetQp::DropFromActiveSet(int position) {
  const int q = static_cast<int>(active_.size());
  is_active_[active_[position]] = 0;
  for (int k = position; k + 1 < q; ++k) {
    r_.col(k).head(k + 2) = r_.col(k + 1).head(k + 2);
    active_[k] = active_[k + 1];
    u_[k] = u_[k + 1];
  }
  active_.pop_back();
  // R is now upper Hessenberg from the dropped column on: rotate its rows
  // (and the same columns of J) back to triangular form.
  for (int k = position; k + 1 < q; ++k) {
    const double a = r_(k, k), bk = r_(k + 1, k);
    if (bk == 0.0) continue;
    // Not std::hypot: its guard against overflow is not needed at the size
    // of these entries, and it took 18 % of a solve when additions used
    // Givens rotations too.
    const double h = std::sqrt(a * a + bk * bk);
    const double cs = a / h, sn = bk / h;
    r_(k, k) = h;
    r_(k + 1, k) = 0.0;
    const int rest = q - 2 - k;  // columns k + 1 .. q - 2
    if (rest > 0) {
      Rotate(cs, sn, r_.row(k).segment(k + 1, rest),
             r_.row(k + 1).segment(k + 1, rest));
    }
    Rotate(cs, sn, j_.col(k), j_.col(k + 1));
  }
}

DualActiveSetQp::Result DualActiveSetQp::Solve(
    const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const RowMajorMatrix& A,
    const Eigen::VectorXd& b, const Eigen::VectorXd& lo,
    const Eigen::VectorXd& hi, const std::vector<int>& first) {
  Result result;
  const int n = static_cast<int>(g.size());
  const int m = static_cast<int>(b.size());
  if (H.rows() != n || H.cols() != n || A.rows() != m ||
      (m > 0 && A.cols() != n) || lo.size() != n || hi.size() != n) {
    result.message = "dual active-set QP: inconsistent dimensions";
    return result;
  }
  n_ = n;
  m_ = m;
  llt_.compute(H);
  if (llt_.info() != Eigen::Success) {
    result.message = kNotPositiveDefinite;
    return result;
  }
  // J = L^-T, x = -H^-1 g = -J J^T g: the minimiser with no constraint.
  j_.setIdentity(n, n);
  llt_.matrixU().solveInPlace(j_);
  d_.resize(n);
  for (int k = 0; k < n; ++k) d_[k] = j_.col(k).dot(g);
  x_.noalias() = j_ * d_;
  x_ = -x_;
  r_.resize(n, n);
  u_.resize(n);
  z_.resize(n);
  dual_step_.resize(n);
  householder_.resize(n);
  active_.clear();
  const int num_constraints = m + 2 * n;
  is_active_.assign(num_constraints, 0);
  // Copied into flags before anything else changes: `first` may be a copy
  // of an earlier active_set().
  is_first_.assign(num_constraints, 0);
  for (int c : first) {
    if (c >= 0 && c < num_constraints) is_first_[c] = 1;
  }
  row_norm_.resize(m);
  NonzeroPrefixLengths(A, &prefix_);
  for (int c = 0; c < m; ++c) {
    const double norm = A.row(c).norm();
    row_norm_[c] = norm > 0.0 ? norm : 1.0;
  }
  const int max_changes =
      10 + options_.max_changes_per_constraint * num_constraints;

  while (true) {
    // The most violated constraint, each measured by its distance; among
    // those of `first` while any of them is violated.
    if (!x_.allFinite()) {
      result.message = kNonFinite;
      return result;
    }
    const double x_scale = InfNorm(x_);
    slack_.resize(m);
    for (int c = 0; c < m; ++c) slack_[c] = Slack(A, b, lo, hi, c);
    int p = -1, p_first = -1;
    double worst = 0.0, worst_first = 0.0;
    auto consider = [&](int c, double distance) {
      if (distance < worst) {
        worst = distance;
        p = c;
      }
      if (is_first_[c] && distance < worst_first) {
        worst_first = distance;
        p_first = c;
      }
    };
    for (int c = 0; c < m; ++c) {
      if (is_active_[c]) continue;
      const double s = slack_[c];
      if (!(s < -kViolation * (1.0 + std::abs(b[c]) + row_norm_[c] * x_scale)))
        continue;
      consider(c, s / row_norm_[c]);
    }
    for (int j = 0; j < n; ++j) {
      if (std::isfinite(hi[j]) && !is_active_[m + j]) {
        const double s = hi[j] - x_[j];
        if (s < -kViolation * (1.0 + std::abs(hi[j]) + std::abs(x_[j]))) {
          consider(m + j, s);
        }
      }
      if (std::isfinite(lo[j]) && !is_active_[m + n + j]) {
        const double s = x_[j] - lo[j];
        if (s < -kViolation * (1.0 + std::abs(lo[j]) + std::abs(x_[j]))) {
          consider(m + n + j, s);
        }
      }
    }
    if (p_first >= 0) p = p_first;
    if (p < 0) return Check(H, g, A, b, lo, hi, result);

    // Move towards meeting p, dropping the active constraints whose
    // multipliers reach zero on the way, until p is met and made active.
    double slack_p = Slack(A, b, lo, hi, p);
    double u_p = 0.0;
    while (true) {
      if (result.changes >= max_changes) {
        result.message = kChangeCap;
        return result;
      }
      const int q = static_cast<int>(active_.size());
      ProjectNormal(A, p);
      // Primal direction z in the null space of the active normals, dual
      // direction R^-1 d_1..q.
      if (q < n) {
        z_.noalias() = j_.rightCols(n - q) * d_.tail(n - q);
      } else {
        z_.setZero();
      }
      double t_dual = kInf;
      int drop = -1;
      if (q > 0) {
        // R^-1 d by columns. Not Eigen's triangular solve: this object's
        // instance of it would be the one the linker keeps for Ceres' QR too,
        // compiled with other flags than Ceres', and change its rounding.
        dual_step_.head(q) = d_.head(q);
        for (int j = q - 1; j >= 0; --j) {
          dual_step_[j] /= r_(j, j);
          dual_step_.head(j) -= dual_step_[j] * r_.col(j).head(j);
        }
        for (int i = 0; i < q; ++i) {
          if (dual_step_[i] > 0.0 && u_[i] / dual_step_[i] < t_dual) {
            t_dual = u_[i] / dual_step_[i];
            drop = i;
          }
        }
      }
      const double tail = q < n ? d_.tail(n - q).squaredNorm() : 0.0;
      double t_primal = kInf;
      if (tail > kDependent * kDependent * d_.squaredNorm()) {
        t_primal = -slack_p / tail;
      }
      if (!std::isfinite(t_dual) && !std::isfinite(t_primal)) {
        result.status = Status::kInfeasible;
        result.message = kInfeasibleMessage;
        return result;
      }
      const double t = std::min(t_dual, t_primal);
      for (int i = 0; i < q; ++i) {
        u_[i] = std::max(0.0, u_[i] - t * dual_step_[i]);
      }
      u_p += t;
      ++result.changes;
      if (std::isfinite(t_primal)) x_ += t * z_;
      if (t_primal <= t_dual) {
        AddToActiveSet(p);
        u_[q] = u_p;
        break;
      }
      u_[drop] = 0.0;
      DropFromActiveSet(drop);
      if (std::isfinite(t_primal)) slack_p = Slack(A, b, lo, hi, p);
    }
  }
}

DualActiveSetQp::Result DualActiveSetQp::Check(
    const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const RowMajorMatrix& A,
    const Eigen::VectorXd& b, const Eigen::VectorXd& lo,
    const Eigen::VectorXd& hi, Result result) {
  const int n = n_, m = m_;
  y_.setZero(m);
  hx_.noalias() = H.selfadjointView<Eigen::Lower>() * x_;
  stationarity_ = hx_ + g;
  // Complementarity: every active constraint holds with equality, to the
  // round-off of its own terms (a relative measure: u times the slack would
  // grow with the multiplier, which the exact solution does not need).
  const double x_scale = InfNorm(x_);
  double worst_active = 0.0, bound_multiplier = 0.0;
  for (size_t i = 0; i < active_.size(); ++i) {
    const int c = active_[i];
    const double u = u_[static_cast<Eigen::Index>(i)];
    double size = 1.0 + x_scale;
    if (c < m) {
      y_[c] = u;
      size = 1.0 + std::abs(b[c]) + row_norm_[c] * x_scale;
    } else if (c < m + n) {
      stationarity_[c - m] += u;
      size += std::abs(hi[c - m]);
    } else {
      stationarity_[c - m - n] -= u;
      size += std::abs(lo[c - m - n]);
    }
    if (c >= m) bound_multiplier = std::max(bound_multiplier, u);
    worst_active =
        std::max(worst_active, std::abs(Slack(A, b, lo, hi, c)) / size);
  }
  double aty = 0.0;
  if (m > 0) {
    aty_.noalias() = A.transpose() * y_;
    stationarity_ += aty_;
    aty = InfNorm(aty_);  // for the scale
  }
  double primal = 0.0;
  for (int c = 0; c < m; ++c)
    primal = std::max(primal, -Slack(A, b, lo, hi, c));
  for (int j = 0; j < n; ++j) {
    if (std::isfinite(hi[j])) primal = std::max(primal, x_[j] - hi[j]);
    if (std::isfinite(lo[j])) primal = std::max(primal, lo[j] - x_[j]);
  }
  const double scale_x =
      1.0 + InfNorm(g) + std::max({InfNorm(hx_), aty, bound_multiplier});
  const double scale_b = 1.0 + InfNorm(b);
  const double error = std::max(
      {InfNorm(stationarity_) / scale_x, primal / scale_b, worst_active});
  if (!(error <= options_.tolerance)) {
    result.message = kInaccurate;
    return result;
  }
  result.status = Status::kSolved;
  result.message = kSolved;
  return result;
}

}  // namespace internal
}  // namespace riskmpc
