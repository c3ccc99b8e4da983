// The plain unscented transform (paper eqs. 3 and 5-8): sigma points and
// weights for the scaled (alpha, beta, kappa), symmetric (lambda) and
// cubature point sets, the lower-triangular matrix square root they use, and
// the transform of a Gaussian (mean, covariance) through a vector function.
//
// The "ut" propagator uses the same weights and square root; this header
// exposes them for filters, tests and offline analysis.
//
//   riskmpc::UnscentedTransform::Options options;  // scaled, alpha = 1
//   riskmpc::UnscentedTransform ut;
//   std::string error;
//   if (!riskmpc::UnscentedTransform::Create(2, options, &ut, &error)) ...;
//   Eigen::VectorXd mean_out;
//   Eigen::MatrixXd cov_out;
//   ut.Transform(mean, cov,
//                [](const Eigen::VectorXd& x, Eigen::VectorXd* y) {
//                  *y = Eigen::Vector2d(x[0] * std::cos(x[1]),
//                                       x[0] * std::sin(x[1]));
//                  return true;
//                },
//                &mean_out, &cov_out, &error);
#ifndef RISKMPC_PROPAGATION_UNSCENTED_TRANSFORM_H_
#define RISKMPC_PROPAGATION_UNSCENTED_TRANSFORM_H_

#include <Eigen/Core>
#include <functional>
#include <string>

namespace riskmpc {

class UnscentedTransform {
 public:
  enum class PointSet {
    // lambda = alpha^2 (n + kappa) - n; W_c^(0) = W_m^(0) + 1 - alpha^2 + beta.
    kScaled,
    // Julier's original set: lambda given, W_c = W_m.
    kSymmetric,
    // Spherical cubature: lambda = 0, so the centre weight is 0 (the centre
    // point is kept so that index 0 is always the mean).
    kCubature,
  };

  struct Options {
    PointSet point_set = PointSet::kScaled;
    double alpha = 1.0;   // spread of the scaled set, > 0
    double beta = 2.0;    // 2 is optimal for Gaussian inputs
    double kappa = 0.0;   // scaled set: n + kappa must be > 0
    double lambda = 1.0;  // symmetric set: n + lambda must be > 0
    // Checks the options for a state of dimension n.
    bool IsValid(int n, std::string* error) const;
  };

  // Parses "scaled", "symmetric" or "cubature".
  static bool PointSetFromString(const std::string& name, PointSet* set);

  // Builds the weights for dimension n >= 1; false with *error on bad
  // options.
  static bool Create(int n, const Options& options, UnscentedTransform* ut,
                     std::string* error);

  int dimension() const { return n_; }
  int num_points() const { return 2 * n_ + 1; }
  // sqrt(n + lambda): point i is mean + spread * L_i, point n + i is
  // mean - spread * L_i (i = 1..n), L_i the i-th column of the lower
  // Cholesky factor of the covariance; point 0 is the mean.
  double spread() const { return spread_; }
  const Eigen::VectorXd& mean_weights() const { return mean_weights_; }
  const Eigen::VectorXd& cov_weights() const { return cov_weights_; }

  // Points as the columns of an n x (2n + 1) matrix.
  bool SigmaPoints(const Eigen::VectorXd& mean, const Eigen::MatrixXd& cov,
                   Eigen::MatrixXd* points, std::string* error) const;

  // Mean and covariance of y = fn(x) for x ~ N(mean, cov) by eqs. (3)-(4).
  // fn returns false when it cannot evaluate (reported as an error).
  using Function =
      std::function<bool(const Eigen::VectorXd&, Eigen::VectorXd*)>;
  bool Transform(const Eigen::VectorXd& mean, const Eigen::MatrixXd& cov,
                 const Function& fn, Eigen::VectorXd* mean_out,
                 Eigen::MatrixXd* cov_out, std::string* error) const;

 private:
  int n_ = 0;
  double spread_ = 0.0;
  Eigen::VectorXd mean_weights_;
  Eigen::VectorXd cov_weights_;
};

// Lower-triangular L with L L^T = cov for a symmetric positive semi-definite
// cov (only the lower triangle is read). Repair: a Cholesky pivot at or below
// kSquareRootPivotTolerance * max_i cov(i, i) (a direction with no variance,
// or a slightly negative one from round-off or negative UT weights) gives a
// zero column instead of a failure, so a zero covariance has the zero factor
// and a rank-deficient one its exact factor. *num_repaired (optional) counts
// such columns. Fails on a non-square or non-finite input.
inline constexpr double kSquareRootPivotTolerance = 1e-12;
bool LowerSquareRoot(const Eigen::MatrixXd& cov, Eigen::MatrixXd* factor,
                     int* num_repaired, std::string* error);

}  // namespace riskmpc

#endif  // RISKMPC_PROPAGATION_UNSCENTED_TRANSFORM_H_
