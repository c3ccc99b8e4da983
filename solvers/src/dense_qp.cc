#include "dense_qp.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "qp_util.h"

namespace riskmpc {
namespace internal {
namespace {

// The messages of the solves that end early, and of the same with their
// best iterate accepted: static strings, so that a solve allocates nothing.
constexpr char kNonFinite[] = "dense QP: non-finite iterate";
constexpr char kNonFiniteBest[] =
    "dense QP: non-finite iterate, best iterate accepted";
constexpr char kNotPositiveDefinite[] =
    "dense QP: the Newton matrix is not positive definite";
constexpr char kNotPositiveDefiniteBest[] =
    "dense QP: the Newton matrix is not positive definite, best iterate "
    "accepted";
constexpr char kIterationCap[] = "dense QP: iteration cap reached";
constexpr char kIterationCapBest[] =
    "dense QP: iteration cap reached, best iterate accepted";

// Largest alpha in (0, 1] keeping v + alpha dv > 0.
void ShrinkToBoundary(const Eigen::VectorXd& v, const Eigen::VectorXd& dv,
                      double* alpha) {
  for (int i = 0; i < v.size(); ++i) {
    if (dv[i] < 0.0) *alpha = std::min(*alpha, -v[i] / dv[i]);
  }
}

double MaxProduct(const Eigen::VectorXd& t, const Eigen::VectorXd& y) {
  return t.size() > 0 ? (t.array() * y.array()).maxCoeff() : 0.0;
}

double Gap(const Eigen::VectorXd& t, const Eigen::VectorXd& dt,
           const Eigen::VectorXd& y, const Eigen::VectorXd& dy, double a) {
  return ((t + a * dt).array() * (y + a * dy).array()).sum();
}

}  // namespace

DenseQp::Result DenseQp::Solve(
    const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const RowMajorMatrix& A,
    const Eigen::VectorXd& b, const Eigen::VectorXd& lo,
    const Eigen::VectorXd& hi, double elastic_weight) {
  Result result;
  const int n = static_cast<int>(g.size());
  const int m = static_cast<int>(b.size());
  const double w = elastic_weight;
  if (H.rows() != n || H.cols() != n || A.rows() != m ||
      (m > 0 && A.cols() != n) || lo.size() != n || hi.size() != n ||
      !(w > 0.0)) {
    result.message = "dense QP: inconsistent dimensions or weight";
    return result;
  }

  // Starting point: x strictly inside the box, slacks that satisfy the
  // constraints exactly, duals of order one (y1 + y2 = w exactly).
  upper_.clear();
  lower_.clear();
  x_.resize(n);
  for (int i = 0; i < n; ++i) {
    const bool fl = std::isfinite(lo[i]), fu = std::isfinite(hi[i]);
    if (fl) lower_.push_back(i);
    if (fu) upper_.push_back(i);
    double margin = 1.0;
    if (fl && fu) margin = 0.1 * (hi[i] - lo[i]);
    double xi = 0.0;
    if (fl) xi = std::max(xi, lo[i] + margin);
    if (fu) xi = std::min(xi, hi[i] - margin);
    if (fl && fu && hi[i] - lo[i] <= 0.0) xi = lo[i];
    x_[i] = xi;
  }
  const int nu = static_cast<int>(upper_.size());
  const int nl = static_cast<int>(lower_.size());
  tu_.resize(nu);
  tl_.resize(nl);
  for (int j = 0; j < nu; ++j) {
    tu_[j] = std::max(hi[upper_[j]] - x_[upper_[j]], 1e-8);
  }
  for (int j = 0; j < nl; ++j) {
    tl_[j] = std::max(x_[lower_[j]] - lo[lower_[j]], 1e-8);
  }
  zu_.setOnes(nu);
  zl_.setOnes(nl);
  if (m > 0) {
    ax_.noalias() = A * x_;
  } else {
    ax_.resize(0);
  }
  s_ = (ax_ - b).cwiseMax(0.0).array() + 1.0;
  t1_ = b - ax_ + s_;
  const double y_start = std::min(1.0, 0.5 * w);
  y1_.setConstant(m, y_start);
  y2_.setConstant(m, w - y_start);

  // Row order and groups for the update of A^T S A (see the header).
  std::vector<int>& prefix = prefix_;
  NonzeroPrefixLengths(A, &prefix);
  // Rows by prefix length, ties in row order: a counting sort (prefixes
  // are 0..n), the order of a stable sort without its temporary buffer.
  prefix_start_.assign(n + 2, 0);
  for (int r = 0; r < m; ++r) ++prefix_start_[prefix[r] + 1];
  for (int c = 0; c <= n; ++c) prefix_start_[c + 1] += prefix_start_[c];
  order_.resize(m);
  for (int r = 0; r < m; ++r) order_[prefix_start_[prefix[r]]++] = r;
  sorted_a_.resize(m, n);
  for (int r = 0; r < m; ++r) sorted_a_.row(r) = A.row(order_[r]);
  group_end_.clear();
  group_width_.clear();
  for (int k = 1; k <= kGroups && m > 0; ++k) {
    const int end = static_cast<int>((static_cast<long>(m) * k) / kGroups);
    if (end == 0 || (!group_end_.empty() && end == group_end_.back())) {
      continue;
    }
    group_end_.push_back(end);
    group_width_.push_back(prefix[order_[end - 1]]);
  }
  const int num_pairs = 2 * m + nu + nl;
  const double scale_g = 1.0 + InfNorm(g);
  const double scale_b = 1.0 + InfNorm(b);
  const double tol = options_.tolerance;
  Eigen::VectorXd &rc1 = rc1_, &rc2 = rc2_, &rcu = rcu_, &rcl = rcl_;
  double best_error = std::numeric_limits<double>::infinity();
  int stall = 0;  // iterations since the KKT error last fell by 10 %
  for (int it = 0; it < options_.max_iterations; ++it) {
    result.iterations = it;
    // Residuals of the KKT system.
    rx_.noalias() = H.selfadjointView<Eigen::Lower>() * x_;
    rx_ += g;
    if (m > 0) rx_.noalias() += A.transpose() * y1_;
    for (int j = 0; j < nu; ++j) rx_[upper_[j]] += zu_[j];
    for (int j = 0; j < nl; ++j) rx_[lower_[j]] -= zl_[j];
    rs_ = (w - y1_.array() - y2_.array()).matrix();
    if (m > 0) {
      r1_.noalias() = A * x_;
      r1_ += t1_ - s_ - b;
    } else {
      r1_.resize(0);
    }
    ru_.resize(nu);
    rl_.resize(nl);
    for (int j = 0; j < nu; ++j) {
      ru_[j] = x_[upper_[j]] + tu_[j] - hi[upper_[j]];
    }
    for (int j = 0; j < nl; ++j) {
      rl_[j] = -x_[lower_[j]] + tl_[j] + lo[lower_[j]];
    }
    const double gap = t1_.dot(y1_) + s_.dot(y2_) + tu_.dot(zu_) + tl_.dot(zl_);
    const double mu = num_pairs > 0 ? gap / num_pairs : 0.0;
    if (!std::isfinite(mu) || !rx_.allFinite()) {
      result.message = kNonFinite;
      return Best(best_error, result);
    }
    const double primal = std::max({InfNorm(r1_), InfNorm(ru_), InfNorm(rl_)});
    // Every pair, not only their mean: an active bound must be tight.
    const double worst_pair =
        std::max({MaxProduct(t1_, y1_), MaxProduct(s_, y2_),
                  MaxProduct(tu_, zu_), MaxProduct(tl_, zl_)});
    // Dual residual relative to the terms it balances, so that round-off
    // in A^T y at large multipliers does not block convergence.
    hx_.noalias() = H.selfadjointView<Eigen::Lower>() * x_;
    if (m > 0) aty_.noalias() = A.transpose() * y1_;
    const double scale_x =
        scale_g + std::max(InfNorm(hx_), m > 0 ? InfNorm(aty_) : 0.0);
    const double error =
        std::max({InfNorm(rx_) / scale_x, InfNorm(rs_) / (1.0 + w),
                  primal / scale_b, worst_pair / scale_g});
    if (error <= tol) {
      result.ok = true;
      result.message = "dense QP: converged";
      return result;
    }
    if (error < 0.9 * best_error)
      stall = 0;
    else
      ++stall;
    if (error < best_error) {
      best_error = error;
      best_x_ = x_;
      best_s_ = s_;
      best_y1_ = y1_;
    }

    // Eliminated matrix M = H + A^T S A + W_box, factored once for the
    // predictor and the corrector.
    w1_ = (y1_.array() / t1_.array()).matrix();
    w2_ = (y2_.array() / s_.array()).matrix();
    d_ = w1_ + w2_;
    sdiag_ = (w1_.array() * w2_.array() / d_.array()).matrix();
    wu_ = (zu_.array() / tu_.array()).matrix();
    wl_ = (zl_.array() / tl_.array()).matrix();
    m_ = H;
    if (m > 0) {
      scaled_a_.resize(m, n);
      for (int r = 0; r < m; ++r) {
        scaled_a_.row(r) = std::sqrt(sdiag_[order_[r]]) * sorted_a_.row(r);
      }
      int start = 0;
      for (size_t k = 0; k < group_end_.size(); ++k) {
        const int rows = group_end_[k] - start, width = group_width_[k];
        if (rows > 0 && width > 0) {
          m_.topLeftCorner(width, width)
              .selfadjointView<Eigen::Lower>()
              .rankUpdate(scaled_a_.block(start, 0, rows, width).transpose());
        }
        start = group_end_[k];
      }
    }
    for (int j = 0; j < nu; ++j) m_(upper_[j], upper_[j]) += wu_[j];
    for (int j = 0; j < nl; ++j) m_(lower_[j], lower_[j]) += wl_[j];
    llt_.compute(m_);
    if (llt_.info() != Eigen::Success) {
      // Semidefinite H with free directions: a small shift keeps the step
      // defined; the residuals decide convergence, not this matrix.
      const double shift = 1e-10 * (1.0 + m_.diagonal().cwiseAbs().maxCoeff());
      m_.diagonal().array() += shift;
      llt_.compute(m_);
      if (llt_.info() != Eigen::Success) {
        result.message = kNotPositiveDefinite;
        return Best(best_error, result);
      }
    }

    // Predictor (affine scaling).
    rc1 = (t1_.array() * y1_.array()).matrix();
    rc2 = (s_.array() * y2_.array()).matrix();
    rcu = (tu_.array() * zu_.array()).matrix();
    rcl = (tl_.array() * zl_.array()).matrix();
    Direction(A, rc1, rc2, rcu, rcl);
    const double alpha_aff = std::min(1.0, MaxStep());
    const double gap_aff = Gap(t1_, dt1_, y1_, dy1_, alpha_aff) +
                           Gap(s_, ds_, y2_, dy2_, alpha_aff) +
                           Gap(tu_, dtu_, zu_, dzu_, alpha_aff) +
                           Gap(tl_, dtl_, zl_, dzl_, alpha_aff);
    const double sigma =
        mu > 0.0 ? std::pow(std::max(0.0, gap_aff / num_pairs) / mu, 3) : 0.0;
    // The floor keeps the barrier from collapsing far below the tolerance,
    // where y / t blows up and the Newton matrix loses all accuracy.
    const double target =
        std::max(std::min(sigma, 1.0) * mu, 1e-2 * tol * scale_g);

    // Corrector: second-order term of the affine step and centring.
    rc1.array() += dt1_.array() * dy1_.array() - target;
    rc2.array() += ds_.array() * dy2_.array() - target;
    rcu.array() += dtu_.array() * dzu_.array() - target;
    rcl.array() += dtl_.array() * dzl_.array() - target;
    Direction(A, rc1, rc2, rcu, rcl);
    double alpha = std::min(1.0, 0.995 * MaxStep());
    // Near-degenerate instances (a variable with almost no curvature whose
    // Newton step spans its whole box) can make the full steps cycle between
    // the two bounds without progress; a halved step breaks the cycle.
    if (stall >= 2) alpha *= 0.5;
    x_ += alpha * dx_;
    s_ += alpha * ds_;
    t1_ += alpha * dt1_;
    y1_ += alpha * dy1_;
    y2_ += alpha * dy2_;
    tu_ += alpha * dtu_;
    zu_ += alpha * dzu_;
    tl_ += alpha * dtl_;
    zl_ += alpha * dzl_;
  }
  result.iterations = options_.max_iterations;
  result.message = kIterationCap;
  return Best(best_error, result);
}

DenseQp::Result DenseQp::Best(double best_error, Result result) {
  // Accurate enough for a step of the outer SQP even if not to tolerance.
  if (best_error <= options_.acceptable_tolerance) {
    x_ = best_x_;
    s_ = best_s_;
    y1_ = best_y1_;
    result.ok = true;
    result.message = result.message == kNonFinite ? kNonFiniteBest
                     : result.message == kNotPositiveDefinite
                         ? kNotPositiveDefiniteBest
                         : kIterationCapBest;
  }
  return result;
}

void DenseQp::Direction(const RowMajorMatrix& A, const Eigen::VectorXd& rc1,
                        const Eigen::VectorXd& rc2, const Eigen::VectorXd& rcu,
                        const Eigen::VectorXd& rcl) {
  const int m = static_cast<int>(rc1.size());
  const int nu = static_cast<int>(upper_.size());
  const int nl = static_cast<int>(lower_.size());
  // Eliminate t1, y1, s, y2 and the bound pairs (see the header).
  Eigen::VectorXd &p1 = p1_, &q1 = q1_, &e1 = e1_, &rhs = rhs_;
  p1 = ((y1_.array() * r1_.array() - rc1.array()) / t1_.array()).matrix();
  q1 = (p1.array() - rc2.array() / s_.array() - rs_.array()).matrix();
  e1 = (p1.array() - w1_.array() / d_.array() * q1.array()).matrix();
  rhs = -rx_;
  if (m > 0) rhs.noalias() -= A.transpose() * e1;
  for (int j = 0; j < nu; ++j) {
    rhs[upper_[j]] -= (zu_[j] * ru_[j] - rcu[j]) / tu_[j];
  }
  for (int j = 0; j < nl; ++j) {
    rhs[lower_[j]] += (zl_[j] * rl_[j] - rcl[j]) / tl_[j];
  }
  dx_ = llt_.solve(rhs);
  Eigen::VectorXd& adx = adx_;
  if (m > 0) {
    adx.noalias() = A * dx_;
  } else {
    adx.resize(0);
  }
  ds_ = ((w1_.array() * adx.array() + q1.array()) / d_.array()).matrix();
  dy1_ = (w1_.array() * (adx - ds_).array() + p1.array()).matrix();
  dt1_ = -r1_ - adx + ds_;
  dy2_ = (-w2_.array() * ds_.array() - rc2.array() / s_.array()).matrix();
  dtu_.resize(nu);
  dzu_.resize(nu);
  for (int j = 0; j < nu; ++j) {
    dtu_[j] = -ru_[j] - dx_[upper_[j]];
    dzu_[j] = (-rcu[j] - zu_[j] * dtu_[j]) / tu_[j];
  }
  dtl_.resize(nl);
  dzl_.resize(nl);
  for (int j = 0; j < nl; ++j) {
    dtl_[j] = -rl_[j] + dx_[lower_[j]];
    dzl_[j] = (-rcl[j] - zl_[j] * dtl_[j]) / tl_[j];
  }
}

double DenseQp::MaxStep() const {
  double alpha = 1.0 / 0.995;  // so that 0.995 * alpha can reach 1
  ShrinkToBoundary(t1_, dt1_, &alpha);
  ShrinkToBoundary(y1_, dy1_, &alpha);
  ShrinkToBoundary(s_, ds_, &alpha);
  ShrinkToBoundary(y2_, dy2_, &alpha);
  ShrinkToBoundary(tu_, dtu_, &alpha);
  ShrinkToBoundary(zu_, dzu_, &alpha);
  ShrinkToBoundary(tl_, dtl_, &alpha);
  ShrinkToBoundary(zl_, dzl_, &alpha);
  return alpha;
}

}  // namespace internal
}  // namespace riskmpc
