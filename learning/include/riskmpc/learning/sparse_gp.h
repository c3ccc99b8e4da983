// Sparse GP regression for windows of thousands of points: the variational
// free-energy approximation (VFE, Titsias 2009) with m inducing inputs Z.
// Prediction is that of the Deterministic Training Conditional,
//   mean(x) = k_u(x)^T (sn2 Kuu + Kuf Kfu)^-1 Kuf y,
//   var(x)  = k(x, x) - k_u^T (Kuu^-1 - (Kuu + Kuf Kfu / sn2)^-1) k_u [+ sn2],
// in O(m) + O(m^2) per point, with the same interface (and analytic
// Jacobians) as GaussianProcess; Fit costs O(N m^2). VFE rather than FITC
// because its bound (Elbo()) is a true lower bound of the exact log marginal
// likelihood and it does not underestimate the noise. With Z equal to the
// training inputs it reproduces the exact GP. Hyperparameters are given (for
// example learned by an exact GP on a subset) and shared by all outputs.
//
//   riskmpc::SparseGp::Options options;
//   options.num_inducing = 50;  // a seeded random subset of the data
//   riskmpc::SparseGp gp(options);
//   gp.Fit(X, Y, riskmpc::GpHyperparameters::Default(6), &report);
//   gp.Predict(x, mean, var, dmean, dvar);
#ifndef RISKMPC_LEARNING_SPARSE_GP_H_
#define RISKMPC_LEARNING_SPARSE_GP_H_

#include <cstdint>
#include <string>

#include "riskmpc/core/types.h"
#include "riskmpc/learning/gaussian_process.h"

namespace riskmpc {

class SparseGp {
 public:
  struct Options {
    int num_inducing = 50;           // m, used when Fit is not given Z
    uint64_t seed = 0;               // for choosing the inducing subset
    bool standardize_inputs = true;  // as GaussianProcess::Options
    bool standardize_outputs = true;
    GpVariance variance = GpVariance::kWithNoise;
    // Added to the diagonal of Kuu, relative to sf2: inducing inputs close
    // together make Kuu nearly singular.
    double jitter = 1e-8;
    bool IsValid(std::string* error) const;
  };

  SparseGp() : SparseGp(Options()) {}
  explicit SparseGp(const Options& options) : options_(options) {}

  // Inducing inputs: a random subset (seeded) of min(num_inducing, M) rows.
  bool Fit(const Matrix& X, const Matrix& Y, const GpHyperparameters& hyper,
           GpFitReport* report);
  // Inducing inputs Z (m x d, raw units) given.
  bool Fit(const Matrix& X, const Matrix& Y, const GpHyperparameters& hyper,
           const Matrix& Z, GpFitReport* report);

  bool fitted() const { return num_inducing_ > 0; }
  int NumInputs() const { return input_dim_; }
  int NumOutputs() const { return output_dim_; }
  int NumInducing() const { return num_inducing_; }
  // Const, allocation-free for m <= 1024, thread-safe; as GaussianProcess.
  bool Predict(const double* x, double* mean, double* variance,
               double* mean_jacobian, double* variance_jacobian) const;
  // The VFE lower bound of the log marginal likelihood (standardised units,
  // summed over outputs), also in GpFitReport::total_log_marginal_likelihood.
  double Elbo() const { return elbo_; }

 private:
  Options options_;
  int input_dim_ = 0, output_dim_ = 0, num_inducing_ = 0;
  GpHyperparameters hyper_;
  Vector inv_lengthscales_, x_mean_, x_scale_, y_mean_, y_scale_;
  // Standardised Z / l, inducing input i in row i; PaddedRows(m) x d.
  Matrix points_;
  // Lower factors, each mirrored (its transpose above the diagonal).
  Matrix lu_;                         // chol(Kuu + jitter)
  Matrix lb_;                         // chol(I + A A^T), A = Lu^-1 Kuf / sn
  Vector lu_inv_diag_, lb_inv_diag_;  // reciprocals of their diagonals
  Matrix alpha_;                      // m x p
  double elbo_ = 0.0;
};

}  // namespace riskmpc

#endif  // RISKMPC_LEARNING_SPARSE_GP_H_
