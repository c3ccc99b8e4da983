#include "riskmpc/propagation/unscented_transform.h"

#include <cmath>
#include <cstdio>
#include <vector>

#include "propagation_internal.h"

namespace riskmpc {
namespace {

std::string Str(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

}  // namespace

bool UnscentedTransform::Options::IsValid(int n, std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = "UnscentedTransform::Options." + m;
    return false;
  };
  if (n < 1) return fail("dimension must be >= 1, got " + std::to_string(n));
  switch (point_set) {
    case PointSet::kScaled:
      if (!(alpha > 0.0) || !std::isfinite(alpha)) {
        return fail("alpha must be > 0, got " + Str(alpha));
      }
      if (!std::isfinite(beta)) return fail("beta must be finite");
      if (!(n + kappa > 0.0)) {
        return fail("kappa must exceed -n = " + std::to_string(-n) + ", got " +
                    Str(kappa));
      }
      break;
    case PointSet::kSymmetric:
      if (!(n + lambda > 0.0) || !std::isfinite(lambda)) {
        return fail("lambda must exceed -n = " + std::to_string(-n) + ", got " +
                    Str(lambda));
      }
      break;
    case PointSet::kCubature:
      break;
  }
  return true;
}

bool UnscentedTransform::PointSetFromString(const std::string& name,
                                            PointSet* set) {
  if (name == "scaled") {
    *set = PointSet::kScaled;
  } else if (name == "symmetric") {
    *set = PointSet::kSymmetric;
  } else if (name == "cubature") {
    *set = PointSet::kCubature;
  } else {
    return false;
  }
  return true;
}

bool UnscentedTransform::Create(int n, const Options& options,
                                UnscentedTransform* ut, std::string* error) {
  if (!options.IsValid(n, error)) return false;
  double lambda = 0.0, wm0 = 0.0, wc0 = 0.0;
  switch (options.point_set) {
    case PointSet::kScaled:
      lambda = options.alpha * options.alpha * (n + options.kappa) - n;
      wm0 = lambda / (n + lambda);
      wc0 = wm0 + 1.0 - options.alpha * options.alpha + options.beta;
      break;
    case PointSet::kSymmetric:
      lambda = options.lambda;
      wm0 = wc0 = lambda / (n + lambda);
      break;
    case PointSet::kCubature:
      lambda = 0.0;
      wm0 = wc0 = 0.0;
      break;
  }
  // Both weight vectors share the denominator 2 (n + lambda) off the centre.
  const double wi = 1.0 / (2.0 * (n + lambda));
  ut->n_ = n;
  ut->spread_ = std::sqrt(n + lambda);
  ut->mean_weights_.setConstant(2 * n + 1, wi);
  ut->cov_weights_.setConstant(2 * n + 1, wi);
  ut->mean_weights_[0] = wm0;
  ut->cov_weights_[0] = wc0;
  return true;
}

bool LowerSquareRoot(const Eigen::MatrixXd& cov, Eigen::MatrixXd* factor,
                     int* num_repaired, std::string* error) {
  if (cov.rows() != cov.cols() || cov.rows() == 0) {
    if (error) {
      *error = "LowerSquareRoot: covariance is " + std::to_string(cov.rows()) +
               " x " + std::to_string(cov.cols()) + ", not square";
    }
    return false;
  }
  if (!cov.allFinite()) {
    if (error) *error = "LowerSquareRoot: covariance is not finite";
    return false;
  }
  const int n = static_cast<int>(cov.rows());
  std::vector<double> s(n * n), l(n * n);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) s[r * n + c] = cov(r, c);
  }
  const int repaired = internal::RepairedCholesky(n, s.data(), l.data());
  factor->resize(n, n);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) (*factor)(r, c) = l[r * n + c];
  }
  if (num_repaired) *num_repaired = repaired;
  return true;
}

bool UnscentedTransform::SigmaPoints(const Eigen::VectorXd& mean,
                                     const Eigen::MatrixXd& cov,
                                     Eigen::MatrixXd* points,
                                     std::string* error) const {
  if (mean.size() != n_ || cov.rows() != n_ || cov.cols() != n_) {
    if (error) {
      *error = "UnscentedTransform: mean has " + std::to_string(mean.size()) +
               " entries and covariance is " + std::to_string(cov.rows()) +
               " x " + std::to_string(cov.cols()) + " for dimension " +
               std::to_string(n_);
    }
    return false;
  }
  if (!mean.allFinite()) {
    if (error) *error = "UnscentedTransform: mean is not finite";
    return false;
  }
  Eigen::MatrixXd factor;
  if (!LowerSquareRoot(cov, &factor, nullptr, error)) return false;
  points->resize(n_, 2 * n_ + 1);
  points->col(0) = mean;
  for (int i = 0; i < n_; ++i) {
    points->col(1 + i) = mean + spread_ * factor.col(i);
    points->col(1 + n_ + i) = mean - spread_ * factor.col(i);
  }
  return true;
}

bool UnscentedTransform::Transform(const Eigen::VectorXd& mean,
                                   const Eigen::MatrixXd& cov,
                                   const Function& fn,
                                   Eigen::VectorXd* mean_out,
                                   Eigen::MatrixXd* cov_out,
                                   std::string* error) const {
  Eigen::MatrixXd points;
  if (!SigmaPoints(mean, cov, &points, error)) return false;
  std::vector<Eigen::VectorXd> ys(points.cols());
  for (int i = 0; i < points.cols(); ++i) {
    if (!fn(points.col(i), &ys[i]) || !ys[i].allFinite() ||
        (i > 0 && ys[i].size() != ys[0].size())) {
      if (error) {
        *error = "UnscentedTransform: function failed at sigma point " +
                 std::to_string(i);
      }
      return false;
    }
  }
  const int m = static_cast<int>(ys[0].size());
  // Relative to point 0 (the mean weights sum to one): less cancellation
  // with a large negative centre weight.
  *mean_out = ys[0];
  for (int i = 1; i < points.cols(); ++i) {
    *mean_out += mean_weights_[i] * (ys[i] - ys[0]);
  }
  cov_out->setZero(m, m);
  for (int i = 0; i < points.cols(); ++i) {
    const Eigen::VectorXd d = ys[i] - *mean_out;
    *cov_out += cov_weights_[i] * d * d.transpose();
  }
  return true;
}

}  // namespace riskmpc
