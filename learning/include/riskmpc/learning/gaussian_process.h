// Exact Gaussian-process regression with a squared-exponential (RBF) kernel,
// ARD or single lengthscale, several independent outputs, analytic input
// Jacobians of the predictive mean and variance, and an O(M^2) sliding-window
// update. The learned models of the ego residual and of the obstacle motion
// (gp_residual_model.h, gp_transition_model.h) are built on it.
//
//   riskmpc::GaussianProcess::Options options;  // standardisation on
//   riskmpc::GaussianProcess gp(options);
//   riskmpc::GpFitReport report;
//   if (!gp.Fit(X, Y, {riskmpc::GpHyperparameters::Default(X.cols())},
//               &report)) {
//     std::cerr << report.message;
//   }
//   double mean[2], var[2], dmean[2 * 6], dvar[2 * 6];
//   gp.Predict(x, mean, var, dmean, dvar);  // X is M x 6, Y is M x 2
//   gp.Slide(x_new, y_new, &report);        // drop the oldest, add one
//
// Kernel (in standardised units z):
//   k(z, z') = sf2 exp(-0.5 sum_j (z_j - z'_j)^2 / l_j^2),  K = k(Z, Z) + sn2
//   I.
#ifndef RISKMPC_LEARNING_GAUSSIAN_PROCESS_H_
#define RISKMPC_LEARNING_GAUSSIAN_PROCESS_H_

#include <string>
#include <vector>

#include "riskmpc/core/types.h"

namespace riskmpc {

// Kernel hyperparameters of one output (or of all outputs when shared). They
// act on standardised inputs and outputs when standardisation is on.
struct GpHyperparameters {
  double signal_variance = 1.0;  // sf2 > 0
  Vector lengthscales;           // size d (ARD) or 1 (one lengthscale)
  double noise_variance = 1e-2;  // sn2 > 0

  // sf2 = 1, all d lengthscales 1 (ARD), sn2 = 1e-2: a sensible start on
  // standardised data.
  static GpHyperparameters Default(int input_dim, bool ard = true);
  // Log-parameters in scikit-learn's theta order for
  // ConstantKernel * RBF + WhiteKernel: [log sf2, log l_1..l_L, log sn2].
  Vector ToLog() const;
  static GpHyperparameters FromLog(const Vector& theta);
  bool IsValid(int input_dim, std::string* error) const;
};

// What the predictive variance means.
enum class GpVariance {
  kLatent,     // variance of f(x): sf2 - k*^T K^-1 k*
  kWithNoise,  // variance of y = f(x) + noise: latent + sn2
};

// Result of Fit, Refit and Slide.
struct GpFitReport {
  bool success = false;
  std::string message;  // the error, or the warnings joined by "; "
  std::vector<std::string> warnings;
  double jitter = 0.0;  // largest diagonal jitter added (0: none needed)
  int num_duplicate_inputs = 0;
  // Log marginal likelihood per output, in standardised units, and the sum.
  std::vector<double> log_marginal_likelihood;
  double total_log_marginal_likelihood = 0.0;
};

class GaussianProcess {
 public:
  struct Options {
    // Subtract the mean and divide by the standard deviation (population,
    // as scikit-learn's normalize_y) of every input column / output column.
    // Constant columns keep scale 1 (reported). Both on by default: the
    // same hyperparameters then suit any units. Off: raw units, as the
    // paper's code.
    bool standardize_inputs = true;
    bool standardize_outputs = true;
    // One set of hyperparameters for all outputs: the kernel matrix, its
    // factor and k* are computed once. Off: one set (and factor) per output.
    bool share_hyperparameters = true;
    // Default kWithNoise, the convention of the paper's code (GPy).
    GpVariance variance = GpVariance::kWithNoise;
    // If the Cholesky factorisation of K + sn2 I fails, jitter
    // initial_jitter * mean(diag K) is added and multiplied by 10 until it
    // succeeds or exceeds max_jitter * mean(diag K) (relative values).
    double initial_jitter = 1e-10;
    double max_jitter = 1e-4;
    // Largest number of points held, for Slide (0: the size of the data
    // given to Fit).
    int window_size = 0;
    bool IsValid(std::string* error) const;
  };

  GaussianProcess() : GaussianProcess(Options()) {}
  explicit GaussianProcess(const Options& options);

  // X is M x d (one input per row), Y is M x p. hyperparameters holds one
  // entry (used for every output) or p entries (requires
  // share_hyperparameters == false). Returns false on bad data (empty, M < 2,
  // NaN or Inf, mismatched sizes, bad hyperparameters) or when the kernel
  // matrix cannot be factored even with max jitter; report->message says
  // why. On failure the previous fit is kept.
  bool Fit(const Matrix& X, const Matrix& Y,
           const std::vector<GpHyperparameters>& hyperparameters,
           GpFitReport* report);
  // Same data (and standardisation), new hyperparameters.
  bool Refit(const std::vector<GpHyperparameters>& hyperparameters,
             GpFitReport* report);
  // Sliding window: appends (x, y) (raw units) and, when window_size points
  // are held, first drops the oldest. O(M^2): the Cholesky factor loses its
  // first row and column (a rank-one update of the rest) and gains a row.
  // Standardisation statistics stay those of the last Fit.
  bool Slide(const double* x, const double* y, GpFitReport* report);

  bool fitted() const { return num_points_ > 0; }
  int NumInputs() const { return input_dim_; }
  int NumOutputs() const { return output_dim_; }
  int NumPoints() const { return num_points_; }
  const Options& options() const { return options_; }
  // Per output (size p, possibly all equal when shared).
  const std::vector<GpHyperparameters>& hyperparameters() const {
    return hyper_;
  }
  // Training data in the units the kernel sees (standardised if on).
  Matrix StandardizedInputs() const;
  Matrix StandardizedTargets() const;
  // Training data in raw units, oldest first.
  Matrix Inputs() const;
  Matrix Targets() const;

  // All outputs at one input x (raw units). Any output pointer may be null;
  // Jacobians are p x d row-major. Const, allocation-free for M <= 1024, and
  // safe to call from several threads at once.
  bool Predict(const double* x, double* mean, double* variance,
               double* mean_jacobian, double* variance_jacobian) const;
  // Many inputs at once (rows of X) with blocked linear algebra; allocates.
  bool PredictBatch(const Matrix& X, Matrix* mean, Matrix* variance) const;

  // Log marginal likelihood of the fit (standardised units), summed over
  // outputs.
  double LogMarginalLikelihood() const;

 private:
  // Outputs sharing one kernel: hyperparameters, points scaled by the
  // lengthscales, Cholesky factor of K + (sn2 + jitter) I, alpha = K^-1 T.
  struct Block {
    std::vector<int> outputs;
    GpHyperparameters hyper;
    Vector inv_lengthscales;  // d
    Matrix points;  // PaddedRows(capacity) x d: z / l, point i in row i
    // capacity x capacity: L in the lower triangle and L^T above it (row i
    // of L is column i from the top), so that both triangular solves and
    // the batch's substitution read contiguous columns.
    Matrix factor;
    Vector inv_diag;  // capacity: 1 / factor(i, i) for i < n
    Matrix alpha;     // capacity x outputs.size()
    double jitter = 0.0;
    double log_det = 0.0;
  };
  bool Validate(const Matrix& X, const Matrix& Y,
                const std::vector<GpHyperparameters>& hyper,
                std::string* error) const;
  bool Factor(const std::vector<GpHyperparameters>& hyper, GpFitReport* report);

  Options options_;
  int input_dim_ = 0;
  int output_dim_ = 0;
  int num_points_ = 0;
  int capacity_ = 0;
  Vector x_mean_, x_scale_, y_mean_, y_scale_;
  Matrix z_;  // standardised inputs, d x capacity (a column per point)
  Matrix t_;  // standardised targets, capacity x p
  std::vector<GpHyperparameters> hyper_;
  std::vector<Block> blocks_;
};

// Log marginal likelihood of targets Y (M x p, each column an independent
// output with the same hyperparameters) at inputs Z (M x d), summed over the
// columns, and its gradient in the log-parameters GpHyperparameters::ToLog().
// No standardisation is applied. Returns false when K + sn2 I is not
// positive definite.
bool GpLogMarginalLikelihood(const Matrix& Z, const Matrix& Y,
                             const GpHyperparameters& hyper, double* value,
                             Vector* gradient, std::string* error);

}  // namespace riskmpc

#endif  // RISKMPC_LEARNING_GAUSSIAN_PROCESS_H_
