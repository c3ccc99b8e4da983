#include "riskmpc/learning/sparse_gp.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "rbf_internal.h"
#include "triangular_internal.h"

namespace riskmpc {

using internal::Num;

bool SparseGp::Options::IsValid(std::string* error) const {
  if (num_inducing < 1) {
    if (error) {
      *error = "SparseGp::Options.num_inducing must be >= 1, got " +
               std::to_string(num_inducing);
    }
    return false;
  }
  if (!(jitter >= 0.0) || !std::isfinite(jitter)) {
    if (error)
      *error = "SparseGp::Options.jitter must be >= 0, got " + Num(jitter);
    return false;
  }
  return true;
}

bool SparseGp::Fit(const Matrix& X, const Matrix& Y,
                   const GpHyperparameters& hyper, GpFitReport* report) {
  const int n = static_cast<int>(X.rows());
  const int m = std::min(options_.num_inducing, n);
  std::vector<int> rows(n);
  std::iota(rows.begin(), rows.end(), 0);
  std::mt19937_64 rng(options_.seed);
  std::shuffle(rows.begin(), rows.end(), rng);
  rows.resize(std::max(m, 0));
  std::sort(rows.begin(), rows.end());
  Matrix z(rows.size(), X.cols());
  for (size_t i = 0; i < rows.size(); ++i) z.row(i) = X.row(rows[i]);
  return Fit(X, Y, hyper, z, report);
}

bool SparseGp::Fit(const Matrix& X, const Matrix& Y,
                   const GpHyperparameters& hyper, const Matrix& Z,
                   GpFitReport* report) {
  GpFitReport local;
  if (report == nullptr) report = &local;
  *report = GpFitReport();
  std::string error;
  auto fail = [&](const std::string& m) {
    report->message = m;
    return false;
  };
  if (!options_.IsValid(&error)) return fail(error);
  if (X.rows() == 0 || X.cols() == 0 || Y.cols() == 0) {
    return fail("empty data: X is " + std::to_string(X.rows()) + " x " +
                std::to_string(X.cols()));
  }
  if (X.rows() != Y.rows()) {
    return fail("mismatched dimensions: X has " + std::to_string(X.rows()) +
                " rows but Y has " + std::to_string(Y.rows()));
  }
  if (X.rows() < 2) {
    return fail("M = " + std::to_string(X.rows()) +
                " training points; a GP needs M >= 2");
  }
  if (Z.rows() < 1 || Z.cols() != X.cols()) {
    return fail("inducing inputs Z must be m x " + std::to_string(X.cols()) +
                " with m >= 1, got " + std::to_string(Z.rows()) + " x " +
                std::to_string(Z.cols()));
  }
  if (!internal::AllFinite(X, "X", &error) ||
      !internal::AllFinite(Y, "Y", &error) ||
      !internal::AllFinite(Z, "Z", &error)) {
    return fail(error);
  }
  const int n = static_cast<int>(X.rows()), d = static_cast<int>(X.cols());
  const int p = static_cast<int>(Y.cols()), m = static_cast<int>(Z.rows());
  if (!hyper.IsValid(d, &error)) return fail(error);
  if (d > 64) {
    return fail("input dimension d = " + std::to_string(d) +
                " exceeds the supported 64");
  }

  Vector xm = Vector::Zero(d), xs = Vector::Ones(d);
  Vector ym = Vector::Zero(p), ys = Vector::Ones(p);
  for (int j = 0; j < d && options_.standardize_inputs; ++j) {
    xm(j) = X.col(j).mean();
    const double s = std::sqrt((X.col(j).array() - xm(j)).square().mean());
    if (s > 1e-12 * std::max(1.0, std::abs(xm(j)))) xs(j) = s;
  }
  for (int o = 0; o < p && options_.standardize_outputs; ++o) {
    ym(o) = Y.col(o).mean();
    const double s = std::sqrt((Y.col(o).array() - ym(o)).square().mean());
    if (s > 1e-12 * std::max(1.0, std::abs(ym(o)))) {
      ys(o) = s;
    } else {
      report->warnings.push_back("target column " + std::to_string(o) +
                                 " is constant (" + Num(ym(o)) + ")");
    }
  }
  const Vector il = hyper.lengthscales.size() == 1
                        ? Vector::Constant(d, 1.0 / hyper.lengthscales(0))
                        : Vector((1.0 / hyper.lengthscales.array()).matrix());
  auto scaled = [&](const Matrix& a) {
    Matrix out(a.rows(), d);
    for (int i = 0; i < a.rows(); ++i) {
      for (int j = 0; j < d; ++j) out(i, j) = (a(i, j) - xm(j)) / xs(j) * il(j);
    }
    return out;
  };
  const Matrix pu = scaled(Z), pf = scaled(X);
  Matrix t(n, p);
  for (int o = 0; o < p; ++o) {
    t.col(o) = ((Y.col(o).array() - ym(o)) / ys(o)).matrix();
  }
  const double sf2 = hyper.signal_variance, sn2 = hyper.noise_variance;
  const double sn = std::sqrt(sn2);

  Matrix kuu(m, m), kuf(m, n);
  Vector q(d);
  for (int b = 0; b < m; ++b) {
    q = pu.row(b).transpose();
    internal::RbfVectorWide(q.data(), pu, m, sf2, kuu.col(b).data());
  }
  for (int i = 0; i < n; ++i) {
    q = pf.row(i).transpose();
    internal::RbfVectorWide(q.data(), pu, m, sf2, kuf.col(i).data());
  }
  kuu.diagonal().array() += options_.jitter * sf2;
  Eigen::LLT<Matrix> llt_u(kuu);
  if (llt_u.info() != Eigen::Success) {
    return fail(
        "Kuu is not positive definite: inducing inputs too close "
        "together; raise SparseGp::Options.jitter (now " +
        Num(options_.jitter) + ")");
  }
  const Matrix lu = llt_u.matrixL();
  Matrix a = lu.triangularView<Eigen::Lower>().solve(kuf) / sn;  // m x n
  Matrix b = Matrix::Identity(m, m);
  b.selfadjointView<Eigen::Lower>().rankUpdate(a);
  Eigen::LLT<Matrix> llt_b(b.selfadjointView<Eigen::Lower>());
  if (llt_b.info() != Eigen::Success) {
    return fail("I + A A^T is not positive definite (numerical failure)");
  }
  const Matrix lb = llt_b.matrixL();
  const Matrix c = lb.triangularView<Eigen::Lower>().solve(a * t) / sn;
  Matrix alpha = lb.transpose().triangularView<Eigen::Upper>().solve(c);
  alpha = lu.transpose().triangularView<Eigen::Upper>().solve(alpha);

  constexpr double kLog2Pi = 1.8378770664093453;
  const double log_det_b = 2.0 * lb.diagonal().array().log().sum();
  const double trace_term = (n * sf2 - sn2 * a.squaredNorm()) / (2.0 * sn2);
  report->log_marginal_likelihood.assign(p, 0.0);
  double elbo = 0.0;
  for (int o = 0; o < p; ++o) {
    const double fit = t.col(o).squaredNorm() / sn2 - c.col(o).squaredNorm();
    const double v = -0.5 * n * kLog2Pi -
                     0.5 * (n * std::log(sn2) + log_det_b) - 0.5 * fit -
                     trace_term;
    report->log_marginal_likelihood[o] = v;
    elbo += v;
  }
  if (!std::isfinite(elbo) || !alpha.allFinite()) {
    return fail("sparse fit produced non-finite values");
  }
  input_dim_ = d;
  output_dim_ = p;
  num_inducing_ = m;
  hyper_ = hyper;
  inv_lengthscales_ = il;
  x_mean_ = xm;
  x_scale_ = xs;
  y_mean_ = ym;
  y_scale_ = ys;
  points_ = Matrix::Zero(internal::PaddedRows(m), d);  // see RbfVector
  points_.topRows(m) = pu;
  lu_ = lu;
  lb_ = lb;
  lu_inv_diag_.resize(m);
  lb_inv_diag_.resize(m);
  internal::PrepareForSolves(&lu_, m, &lu_inv_diag_);
  internal::PrepareForSolves(&lb_, m, &lb_inv_diag_);
  alpha_ = alpha;
  elbo_ = elbo;
  report->total_log_marginal_likelihood = elbo;
  report->jitter = options_.jitter * sf2;
  report->success = true;
  for (const auto& w : report->warnings) {
    report->message += (report->message.empty() ? "" : "; ") + w;
  }
  return true;
}

bool SparseGp::Predict(const double* x, double* mean, double* variance,
                       double* mean_jacobian, double* variance_jacobian) const {
  if (!fitted()) return false;
  const int d = input_dim_, m = num_inducing_;
  constexpr int kMaxDim = 64;
  if (d > kMaxDim) return false;
  double q[kMaxDim], g[kMaxDim];
  for (int j = 0; j < d; ++j) {
    if (!std::isfinite(x[j])) return false;
    q[j] = (x[j] - x_mean_(j)) / x_scale_(j) * inv_lengthscales_(j);
  }
  internal::Scratch scratch(m, 3);
  double* k = scratch.vec(0);
  double* a = scratch.vec(1);
  double* c = scratch.vec(2);
  const double sf2 = hyper_.signal_variance;
  internal::RbfVectorWide(q, points_, m, sf2, k);
  Eigen::Map<const Vector> kv(k, m);
  for (int o = 0; o < output_dim_; ++o) {
    const double* al = alpha_.col(o).data();
    if (mean)
      mean[o] =
          y_mean_(o) + y_scale_(o) * kv.dot(Eigen::Map<const Vector>(al, m));
    if (mean_jacobian) {
      for (int i = 0; i < m; ++i) c[i] = k[i] * al[i];
      internal::RbfGradient(q, points_, m, c, true, g);
      for (int j = 0; j < d; ++j) {
        mean_jacobian[o * d + j] =
            y_scale_(o) * g[j] * inv_lengthscales_(j) / x_scale_(j);
      }
    }
  }
  if (variance == nullptr && variance_jacobian == nullptr) return true;
  Eigen::Map<Vector> av(a, m), bv(c, m);
  av = kv;
  internal::SolveLower(lu_.data(), lu_.rows(), m, lu_inv_diag_.data(),
                       a);  // a = Lu^-1 k
  bv = av;
  internal::SolveLower(lb_.data(), lb_.rows(), m, lb_inv_diag_.data(),
                       c);  // b = LB^-1 a
  double latent = sf2 - av.squaredNorm() + bv.squaredNorm();
  if (latent < 0.0) latent = 0.0;
  const double var = latent + (options_.variance == GpVariance::kWithNoise
                                   ? hyper_.noise_variance
                                   : 0.0);
  if (variance_jacobian) {
    // w = Lu^-T (a - LB^-T b); d latent / dq = -2 w^T dk/dq.
    internal::SolveUpper(lb_.data(), lb_.rows(), m, lb_inv_diag_.data(), c);
    av -= bv;
    internal::SolveUpper(lu_.data(), lu_.rows(), m, lu_inv_diag_.data(), a);
    for (int i = 0; i < m; ++i) c[i] = k[i] * a[i];
    internal::RbfGradient(q, points_, m, c, false, g);
  }
  for (int o = 0; o < output_dim_; ++o) {
    const double s2 = y_scale_(o) * y_scale_(o);
    if (variance) variance[o] = s2 * var;
    if (variance_jacobian) {
      for (int j = 0; j < d; ++j) {
        variance_jacobian[o * d + j] =
            -2.0 * s2 * g[j] * inv_lengthscales_(j) / x_scale_(j);
      }
    }
  }
  return true;
}

}  // namespace riskmpc
