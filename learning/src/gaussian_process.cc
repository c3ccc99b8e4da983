#include "riskmpc/learning/gaussian_process.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "batch_internal.h"
#include "rbf_internal.h"
#include "riskmpc/core/eigen_blocking.h"
#include "triangular_internal.h"

namespace riskmpc {

using internal::Num;

namespace {

constexpr double kLog2Pi = 1.8378770664093453;
constexpr int kMaxInputDim = 64;  // stack buffers in Predict and Slide

// Eigen's product blocking fixed before main (riskmpc/core/eigen_blocking.h).
[[maybe_unused]] const bool kEigenBlockingPinned = PinEigenBlocking();

// Kernel matrix of points (d x n, divided by lengthscales) without noise.
void KernelMatrix(const Matrix& p, int n, double sf2, Matrix* k) {
  k->resize(n, n);
  for (int b = 0; b < n; ++b) {
    (*k)(b, b) = sf2;
    for (int a = b + 1; a < n; ++a) {
      const double v =
          sf2 * std::exp(-0.5 * (p.col(a) - p.col(b)).squaredNorm());
      (*k)(a, b) = v;
      (*k)(b, a) = v;
    }
  }
}

// s[j] = sum over the pairs b < a of w(a, b) (p(j, a) - p(j, b))^2, for the
// 4 * kChunks rows j0 .. of p (d_pad x n, column-major, rows past the
// input dimension zero). Every s[j] runs over the pairs in the order of b,
// then a, with the operations GCC made of the loop over a alone that gave
// the published closed loops: per column b, the first (n - b - 1) & ~3
// terms as w t, times t, rounded and added; the last (n - b - 1) % 4 as w t,
// times t added in one rounding. One dimension after the other, each sum
// was a chain of n^2 / 2 dependent additions; side by side, four
// dimensions share a vector and a step.
template <int kChunks>
void PairSquareSumsOf(const double* p, int d_pad, int n, const Matrix& w,
                      int j0, double* s) {
  using internal::Double4;
  using internal::FourAt;
  Double4 acc[kChunks];
  for (int c = 0; c < kChunks; ++c) acc[c] = Double4{0.0, 0.0, 0.0, 0.0};
  for (int b = 0; b < n; ++b) {
    Double4 pb[kChunks];
    for (int c = 0; c < kChunks; ++c)
      pb[c] = *FourAt(p + b * d_pad + j0 + 4 * c);
    const double* wb = w.col(b).data();
    const int rounded_end = b + 1 + ((n - b - 1) & ~3);
    int a = b + 1;
    for (; a < rounded_end; ++a) {
      const Double4 wa = {wb[a], wb[a], wb[a], wb[a]};
      for (int c = 0; c < kChunks; ++c) {
        const Double4 t = *FourAt(p + a * d_pad + j0 + 4 * c) - pb[c];
        const Double4 wt = wa * t;
        internal::AddRoundedProduct(wt, t, &acc[c]);
      }
    }
    for (; a < n; ++a) {
      const Double4 wa = {wb[a], wb[a], wb[a], wb[a]};
      for (int c = 0; c < kChunks; ++c) {
        const Double4 t = *FourAt(p + a * d_pad + j0 + 4 * c) - pb[c];
        const Double4 wt = wa * t;
        internal::AddFusedProduct(wt, t, &acc[c]);
      }
    }
  }
  for (int c = 0; c < kChunks; ++c) *FourAt(s + j0 + 4 * c) = acc[c];
}

// PairSquareSumsOf over all rows of p, eight at a time while more than four
// remain.
void PairSquareSums(const double* p, int d_pad, int n, const Matrix& w,
                    double* s) {
  int j0 = 0;
  for (; j0 + 4 < d_pad; j0 += 8) PairSquareSumsOf<2>(p, d_pad, n, w, j0, s);
  if (j0 < d_pad) PairSquareSumsOf<1>(p, d_pad, n, w, j0, s);
}

// One Givens sweep: L L^T + x x^T = L' L'^T, in place (lower, n x n block).
template <typename Derived>
void CholeskyRankOneUpdate(Eigen::MatrixBase<Derived>& l, double* x, int n) {
  for (int k = 0; k < n; ++k) {
    const double lkk = l(k, k);
    const double r = std::hypot(lkk, x[k]);
    const double c = r / lkk, s = x[k] / lkk;
    l(k, k) = r;
    for (int i = k + 1; i < n; ++i) {
      l(i, k) = (l(i, k) + s * x[i]) / c;
      x[i] = c * x[i] - s * l(i, k);
    }
  }
}

}  // namespace

GpHyperparameters GpHyperparameters::Default(int input_dim, bool ard) {
  GpHyperparameters h;
  h.lengthscales = Vector::Ones(ard ? input_dim : 1);
  return h;
}

Vector GpHyperparameters::ToLog() const {
  const int l = static_cast<int>(lengthscales.size());
  Vector theta(l + 2);
  theta(0) = std::log(signal_variance);
  for (int j = 0; j < l; ++j) theta(1 + j) = std::log(lengthscales(j));
  theta(l + 1) = std::log(noise_variance);
  return theta;
}

GpHyperparameters GpHyperparameters::FromLog(const Vector& theta) {
  GpHyperparameters h;
  const int l = static_cast<int>(theta.size()) - 2;
  h.signal_variance = std::exp(theta(0));
  h.lengthscales = theta.segment(1, l).array().exp();
  h.noise_variance = std::exp(theta(l + 1));
  return h;
}

bool GpHyperparameters::IsValid(int input_dim, std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = "GpHyperparameters." + m;
    return false;
  };
  if (!(signal_variance > 0.0) || !std::isfinite(signal_variance)) {
    return fail("signal_variance must be finite and > 0, got " +
                Num(signal_variance));
  }
  if (!(noise_variance > 0.0) || !std::isfinite(noise_variance)) {
    return fail("noise_variance must be finite and > 0, got " +
                Num(noise_variance));
  }
  if (lengthscales.size() != 1 && lengthscales.size() != input_dim) {
    return fail("lengthscales must have 1 or " + std::to_string(input_dim) +
                " entries, got " + std::to_string(lengthscales.size()));
  }
  for (int j = 0; j < lengthscales.size(); ++j) {
    if (!(lengthscales(j) > 0.0) || !std::isfinite(lengthscales(j))) {
      return fail("lengthscales(" + std::to_string(j) +
                  ") must be finite and > 0, got " + Num(lengthscales(j)));
    }
  }
  return true;
}

bool GaussianProcess::Options::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = "GaussianProcess::Options." + m;
    return false;
  };
  if (!(initial_jitter > 0.0) || !std::isfinite(initial_jitter)) {
    return fail("initial_jitter must be > 0, got " + Num(initial_jitter));
  }
  if (!(max_jitter >= initial_jitter) || !std::isfinite(max_jitter)) {
    return fail("max_jitter must be >= initial_jitter, got " + Num(max_jitter));
  }
  if (window_size < 0 || window_size == 1) {
    return fail("window_size must be 0 or >= 2, got " +
                std::to_string(window_size));
  }
  return true;
}

GaussianProcess::GaussianProcess(const Options& options) : options_(options) {}

bool GaussianProcess::Validate(const Matrix& X, const Matrix& Y,
                               const std::vector<GpHyperparameters>& hyper,
                               std::string* error) const {
  std::string e;
  if (!options_.IsValid(&e)) {
    *error = e;
    return false;
  }
  if (X.rows() == 0 || X.cols() == 0 || Y.cols() == 0) {
    *error = "empty data: X is " + std::to_string(X.rows()) + " x " +
             std::to_string(X.cols()) + ", Y is " + std::to_string(Y.rows()) +
             " x " + std::to_string(Y.cols());
    return false;
  }
  if (X.rows() != Y.rows()) {
    *error = "mismatched dimensions: X has " + std::to_string(X.rows()) +
             " rows but Y has " + std::to_string(Y.rows());
    return false;
  }
  if (X.rows() < 2) {
    *error = "M = " + std::to_string(X.rows()) +
             " training points; a GP needs M >= 2";
    return false;
  }
  if (options_.window_size != 0 && X.rows() > options_.window_size) {
    *error = "M = " + std::to_string(X.rows()) +
             " training points exceed Options.window_size = " +
             std::to_string(options_.window_size);
    return false;
  }
  if (X.cols() > kMaxInputDim) {
    *error = "input dimension d = " + std::to_string(X.cols()) +
             " exceeds the supported " + std::to_string(kMaxInputDim);
    return false;
  }
  if (!internal::AllFinite(X, "X", error)) return false;
  if (!internal::AllFinite(Y, "Y", error)) return false;
  if (hyper.empty() ||
      (hyper.size() != 1 && static_cast<int>(hyper.size()) != Y.cols())) {
    *error = "hyperparameters must have 1 or " + std::to_string(Y.cols()) +
             " entries, got " + std::to_string(hyper.size());
    return false;
  }
  if (hyper.size() > 1 && options_.share_hyperparameters) {
    *error = std::to_string(hyper.size()) +
             " hyperparameter sets given but "
             "Options.share_hyperparameters is true (give one)";
    return false;
  }
  for (size_t o = 0; o < hyper.size(); ++o) {
    if (!hyper[o].IsValid(static_cast<int>(X.cols()), &e)) {
      *error = "hyperparameters[" + std::to_string(o) + "]: " + e;
      return false;
    }
  }
  return true;
}

bool GaussianProcess::Fit(const Matrix& X, const Matrix& Y,
                          const std::vector<GpHyperparameters>& hyperparameters,
                          GpFitReport* report) {
  GpFitReport local;
  if (report == nullptr) report = &local;
  *report = GpFitReport();
  std::string error;
  if (!Validate(X, Y, hyperparameters, &error)) {
    report->message = error;
    return false;
  }
  const int n = static_cast<int>(X.rows());
  const int d = static_cast<int>(X.cols());
  const int p = static_cast<int>(Y.cols());

  // Standardisation; a constant column keeps scale 1 (dividing by ~0 would
  // blow up), which is reported since it usually means an unexcited input.
  Vector xm = Vector::Zero(d), xs = Vector::Ones(d);
  Vector ym = Vector::Zero(p), ys = Vector::Ones(p);
  auto stats = [&](const Matrix& a, int c, double* mean, double* scale) {
    *mean = a.col(c).mean();
    *scale = std::sqrt((a.col(c).array() - *mean).square().mean());
    const double tol = 1e-12 * std::max(1.0, std::abs(*mean));
    return *scale > tol;
  };
  for (int j = 0; j < d; ++j) {
    double m, s;
    if (!stats(X, j, &m, &s)) {
      report->warnings.push_back("input column " + std::to_string(j) +
                                 " is constant (" + Num(m) + ")");
      s = 1.0;
    }
    if (options_.standardize_inputs) {
      xm(j) = m;
      xs(j) = s;
    }
  }
  for (int o = 0; o < p; ++o) {
    double m, s;
    if (!stats(Y, o, &m, &s)) {
      report->warnings.push_back("target column " + std::to_string(o) +
                                 " is constant (" + Num(m) +
                                 "): the GP predicts that constant");
      // A unit scale would give the constant a prior variance of sf2 in raw
      // units (1 m^2 per step for an obstacle that never moves sideways);
      // the data say the spread is below resolution, so the scale is set
      // at a thousandth of the value's magnitude.
      s = 1e-3 * std::max(1.0, std::abs(m));
    }
    if (options_.standardize_outputs) {
      ym(o) = m;
      ys(o) = s;
    }
  }
  // Duplicate inputs make K + sn2 I worse conditioned (singular as sn2 -> 0);
  // the jitter policy handles it, and it is reported.
  int duplicates = 0;
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < a; ++b) {
      if (X.row(a) == X.row(b)) {
        ++duplicates;
        break;
      }
    }
  }
  if (duplicates > 0) {
    report->warnings.push_back(std::to_string(duplicates) +
                               " duplicate input row(s)");
  }

  // Build the new state aside and commit it only once it factored, so a
  // failed fit keeps the previous one.
  GaussianProcess next(options_);
  next.input_dim_ = d;
  next.output_dim_ = p;
  next.num_points_ = n;
  next.capacity_ = options_.window_size > 0 ? options_.window_size : n;
  next.x_mean_ = xm;
  next.x_scale_ = xs;
  next.y_mean_ = ym;
  next.y_scale_ = ys;
  next.z_.resize(d, next.capacity_);
  next.t_.resize(next.capacity_, p);
  for (int i = 0; i < n; ++i) {
    next.z_.col(i) =
        ((X.row(i).transpose() - xm).array() / xs.array()).matrix();
    next.t_.row(i) =
        ((Y.row(i).transpose() - ym).array() / ys.array()).transpose();
  }
  report->num_duplicate_inputs = duplicates;
  if (!next.Factor(hyperparameters, report)) return false;
  *this = std::move(next);
  return true;
}

bool GaussianProcess::Refit(const std::vector<GpHyperparameters>& hyper,
                            GpFitReport* report) {
  GpFitReport local;
  if (report == nullptr) report = &local;
  *report = GpFitReport();
  if (!fitted()) {
    report->message = "Refit called before a successful Fit";
    return false;
  }
  std::string error;
  if (!Validate(StandardizedInputs(), StandardizedTargets(), hyper, &error)) {
    report->message = error;
    return false;
  }
  GaussianProcess next(options_);
  next.input_dim_ = input_dim_;
  next.output_dim_ = output_dim_;
  next.num_points_ = num_points_;
  next.capacity_ = capacity_;
  next.x_mean_ = x_mean_;
  next.x_scale_ = x_scale_;
  next.y_mean_ = y_mean_;
  next.y_scale_ = y_scale_;
  next.z_ = z_;
  next.t_ = t_;
  if (!next.Factor(hyper, report)) return false;
  *this = std::move(next);
  return true;
}

bool GaussianProcess::Factor(const std::vector<GpHyperparameters>& hyper,
                             GpFitReport* report) {
  const int n = num_points_, d = input_dim_, p = output_dim_;
  hyper_.assign(p, hyper[0]);
  for (int o = 0; o < p && hyper.size() > 1; ++o) hyper_[o] = hyper[o];
  blocks_.clear();
  const int num_blocks = options_.share_hyperparameters ? 1 : p;
  blocks_.resize(num_blocks);
  report->log_marginal_likelihood.assign(p, 0.0);
  report->total_log_marginal_likelihood = 0.0;
  for (int b = 0; b < num_blocks; ++b) {
    Block& block = blocks_[b];
    if (options_.share_hyperparameters) {
      for (int o = 0; o < p; ++o) block.outputs.push_back(o);
    } else {
      block.outputs.push_back(b);
    }
    block.hyper = hyper_[block.outputs[0]];
    const Vector& l = block.hyper.lengthscales;
    block.inv_lengthscales = l.size() == 1 ? Vector::Constant(d, 1.0 / l(0))
                                           : Vector((1.0 / l.array()).matrix());
    block.points = Matrix::Zero(internal::PaddedRows(capacity_), d);
    for (int i = 0; i < n; ++i) {
      block.points.row(i) =
          (z_.col(i).array() * block.inv_lengthscales.array()).transpose();
    }
    // Factor in place in the capacity-sized storage (no temporaries: this
    // runs at every refit).
    block.factor = Matrix::Zero(capacity_, capacity_);
    Eigen::Ref<Matrix> kl = block.factor.topLeftCorner(n, n);
    const double sf2 = block.hyper.signal_variance;
    const double mean_diag = sf2 + block.hyper.noise_variance;
    double jitter = 0.0;
    for (;;) {
      double q[kMaxInputDim];
      for (int c = 0; c < n; ++c) {
        for (int j = 0; j < d; ++j) q[j] = block.points(c, j);
        internal::RbfVectorWide(q, block.points, n, sf2, &kl(0, c));
        kl(c, c) = mean_diag + jitter;
      }
      Eigen::LLT<Eigen::Ref<Matrix>> llt(kl);
      if (llt.info() == Eigen::Success && (kl.diagonal().array() > 0.0).all()) {
        break;
      }
      jitter =
          jitter == 0.0 ? options_.initial_jitter * mean_diag : 10.0 * jitter;
      if (jitter > options_.max_jitter * mean_diag) {
        report->message = "kernel matrix of output " +
                          std::to_string(block.outputs[0]) +
                          " is not positive definite even with jitter " +
                          Num(options_.max_jitter) +
                          " * mean(diag K) (Options.max_jitter); try a larger "
                          "noise_variance or shorter lengthscales";
        return false;
      }
    }
    if (jitter > 0.0) {
      report->warnings.push_back("jitter " + Num(jitter) +
                                 " added to the kernel diagonal of output " +
                                 std::to_string(block.outputs[0]));
    }
    block.jitter = jitter;
    report->jitter = std::max(report->jitter, jitter);
    const int q = static_cast<int>(block.outputs.size());
    block.alpha = Matrix::Zero(capacity_, q);
    for (int c = 0; c < q; ++c) {
      block.alpha.col(c).head(n) = t_.col(block.outputs[c]).head(n);
    }
    {
      auto a = block.alpha.topRows(n);
      kl.triangularView<Eigen::Lower>().solveInPlace(a);
      kl.transpose().triangularView<Eigen::Upper>().solveInPlace(a);
    }
    block.log_det = 2.0 * kl.diagonal().array().log().sum();
    block.inv_diag = Vector::Zero(capacity_);
    internal::PrepareForSolves(&block.factor, n, &block.inv_diag);
    for (int c = 0; c < q; ++c) {
      const int o = block.outputs[c];
      const double fit = t_.col(o).head(n).dot(block.alpha.col(c).head(n));
      report->log_marginal_likelihood[o] =
          -0.5 * fit - 0.5 * block.log_det - 0.5 * n * kLog2Pi;
      report->total_log_marginal_likelihood +=
          report->log_marginal_likelihood[o];
    }
  }
  report->success = true;
  std::string joined;
  for (const auto& w : report->warnings)
    joined += (joined.empty() ? "" : "; ") + w;
  report->message = joined;
  return true;
}

bool GaussianProcess::Slide(const double* x, const double* y,
                            GpFitReport* report) {
  GpFitReport local;
  if (report == nullptr) report = &local;
  // Keeps the vectors' capacity, so a reused report does not allocate.
  report->success = false;
  report->message.clear();
  report->warnings.clear();
  report->jitter = 0.0;
  report->num_duplicate_inputs = 0;
  report->log_marginal_likelihood.clear();
  report->total_log_marginal_likelihood = 0.0;
  if (!fitted()) {
    report->message = "Slide called before a successful Fit";
    return false;
  }
  const int d = input_dim_, p = output_dim_;
  for (int j = 0; j < d; ++j) {
    if (!std::isfinite(x[j])) {
      report->message = "x[" + std::to_string(j) + "] is " + Num(x[j]) +
                        ": all data must be finite";
      return false;
    }
  }
  for (int o = 0; o < p; ++o) {
    if (!std::isfinite(y[o])) {
      report->message = "y[" + std::to_string(o) + "] is " + Num(y[o]) +
                        ": all data must be finite";
      return false;
    }
  }
  const bool full = num_points_ == capacity_;
  int n = num_points_;
  if (full) {
    // Drop the oldest point: shift the data and, per block, turn
    // [l11 0; l21 L22] into chol(L22 L22^T + l21 l21^T).
    const int m = n - 1;
    for (int i = 0; i < m; ++i) {
      z_.col(i) = z_.col(i + 1);
      t_.row(i) = t_.row(i + 1);
    }
    for (Block& block : blocks_) {
      for (int j = 0; j < d; ++j) {
        double* col = block.points.col(j).data();
        for (int i = 0; i < m; ++i) col[i] = col[i + 1];
      }
      internal::Scratch scratch(m, 1);
      double* l21 = scratch.vec(0);
      for (int i = 0; i < m; ++i) l21[i] = block.factor(i + 1, 0);
      for (int c = 0; c < m; ++c) {
        for (int r = c; r < m; ++r) {
          block.factor(r, c) = block.factor(r + 1, c + 1);
        }
      }
      auto l22 = block.factor.topLeftCorner(m, m);
      CholeskyRankOneUpdate(l22, l21, m);
    }
    n = m;
  }
  double zbuf[kMaxInputDim];
  for (int j = 0; j < d; ++j) zbuf[j] = (x[j] - x_mean_(j)) / x_scale_(j);
  Eigen::Map<const Vector> z(zbuf, d);
  z_.col(n) = z;
  for (int o = 0; o < p; ++o) t_(n, o) = (y[o] - y_mean_(o)) / y_scale_(o);
  bool added = true;
  for (Block& block : blocks_) {
    double q[kMaxInputDim];
    for (int j = 0; j < d; ++j) {
      q[j] = zbuf[j] * block.inv_lengthscales(j);
      block.points(n, j) = q[j];
    }
    internal::Scratch scratch(n, 1);
    double* kv = scratch.vec(0);
    internal::RbfVectorWide(q, block.points, n, block.hyper.signal_variance,
                            kv);
    Eigen::Map<Vector> c(kv, n);
    block.factor.topLeftCorner(n, n)
        .triangularView<Eigen::Lower>()
        .solveInPlace(c);
    const double pivot2 = block.hyper.signal_variance +
                          block.hyper.noise_variance + block.jitter -
                          c.squaredNorm();
    if (!(pivot2 > 0.0)) {
      // Blocks already extended keep a valid factor of n points: give the
      // new point up everywhere (the oldest stays dropped).
      report->message =
          "the new point makes the kernel matrix numerically singular "
          "(pivot " +
          Num(pivot2) +
          "); it was not added; refit with more "
          "jitter or noise";
      added = false;
      break;
    }
    block.factor.row(n).head(n) = c.transpose();
    block.factor(n, n) = std::sqrt(pivot2);
  }
  num_points_ = added ? n + 1 : n;
  n = num_points_;
  report->log_marginal_likelihood.assign(p, 0.0);
  for (Block& block : blocks_) {
    auto l = block.factor.topLeftCorner(n, n).triangularView<Eigen::Lower>();
    for (size_t c = 0; c < block.outputs.size(); ++c) {
      const int o = block.outputs[c];
      block.alpha.col(c).head(n) = t_.col(o).head(n);
      l.solveInPlace(block.alpha.col(c).head(n));
      l.transpose().solveInPlace(block.alpha.col(c).head(n));
    }
    block.log_det = 2.0 * block.factor.diagonal().head(n).array().log().sum();
    internal::PrepareForSolves(&block.factor, n, &block.inv_diag);
    for (size_t c = 0; c < block.outputs.size(); ++c) {
      const int o = block.outputs[c];
      report->log_marginal_likelihood[o] =
          -0.5 * t_.col(o).head(n).dot(block.alpha.col(c).head(n)) -
          0.5 * block.log_det - 0.5 * n * kLog2Pi;
      report->total_log_marginal_likelihood +=
          report->log_marginal_likelihood[o];
    }
    report->jitter = std::max(report->jitter, block.jitter);
  }
  report->success = added;
  return added;
}

Matrix GaussianProcess::StandardizedInputs() const {
  return z_.leftCols(num_points_).transpose();
}
Matrix GaussianProcess::StandardizedTargets() const {
  return t_.topRows(num_points_);
}
Matrix GaussianProcess::Inputs() const {
  Matrix x = StandardizedInputs();
  for (int j = 0; j < input_dim_; ++j) {
    x.col(j) = (x.col(j).array() * x_scale_(j) + x_mean_(j)).matrix();
  }
  return x;
}
Matrix GaussianProcess::Targets() const {
  Matrix y = StandardizedTargets();
  for (int o = 0; o < output_dim_; ++o) {
    y.col(o) = (y.col(o).array() * y_scale_(o) + y_mean_(o)).matrix();
  }
  return y;
}

double GaussianProcess::LogMarginalLikelihood() const {
  double total = 0.0;
  const int n = num_points_;
  for (const Block& block : blocks_) {
    for (size_t c = 0; c < block.outputs.size(); ++c) {
      total +=
          -0.5 *
              t_.col(block.outputs[c]).head(n).dot(block.alpha.col(c).head(n)) -
          0.5 * block.log_det - 0.5 * n * kLog2Pi;
    }
  }
  return total;
}

bool GaussianProcess::Predict(const double* x, double* mean, double* variance,
                              double* mean_jacobian,
                              double* variance_jacobian) const {
  if (!fitted()) return false;
  const int d = input_dim_, n = num_points_;
  double z[kMaxInputDim];
  for (int j = 0; j < d; ++j) {
    if (!std::isfinite(x[j])) return false;
    z[j] = (x[j] - x_mean_(j)) / x_scale_(j);
  }
  // The input gradients (one per output's mean, one per block's variance)
  // wait in a queue of up to four, each with its weights c and its scaled
  // input q, so that the sums of their weights, each a chain of n dependent
  // additions, run side by side (SequentialSums). Every value is computed
  // as it would be alone.
  constexpr int kQueue = 4;
  // One slot where four would not fit the stack: no allocation up to the
  // M the scratch holds anyway.
  const int slots = internal::Scratch::OnStack(n, 2 + kQueue) ? kQueue : 1;
  internal::Scratch scratch(n, 2 + slots);
  double* k = scratch.vec(0);
  double* v = scratch.vec(1);
  struct Pending {
    const Block* block;
    int output;  // -1: the block's variance gradient
    double q[kMaxInputDim];
    const double* c;
  };
  Pending queue[kQueue];
  int queued = 0;
  auto flush = [&]() {
    const double* weights[kQueue];
    double sums[kQueue];
    for (int e = 0; e < queued; ++e) weights[e] = queue[e].c;
    internal::SequentialSums(weights, queued, n, sums);
    double g[kMaxInputDim];
    for (int e = 0; e < queued; ++e) {
      const Pending& pending = queue[e];
      const Block& block = *pending.block;
      internal::RbfGradientWithSum(pending.q, block.points, n, pending.c,
                                   sums[e], pending.output >= 0, g);
      if (pending.output >= 0) {
        const int o = pending.output;
        for (int j = 0; j < d; ++j) {
          mean_jacobian[o * d + j] =
              y_scale_(o) * g[j] * block.inv_lengthscales(j) / x_scale_(j);
        }
        continue;
      }
      for (int o : block.outputs) {
        const double s2 = y_scale_(o) * y_scale_(o);
        for (int j = 0; j < d; ++j) {
          variance_jacobian[o * d + j] =
              -2.0 * s2 * g[j] * block.inv_lengthscales(j) / x_scale_(j);
        }
      }
    }
    queued = 0;
  };
  // The weights of a new gradient, in the next free slot.
  auto enqueue = [&](const Block& block, int output, const double* q) {
    if (queued == slots) flush();
    Pending& pending = queue[queued];
    pending.block = &block;
    pending.output = output;
    for (int j = 0; j < d; ++j) pending.q[j] = q[j];
    double* c = scratch.vec(2 + queued);
    pending.c = c;
    ++queued;
    return c;
  };
  for (const Block& block : blocks_) {
    double q[kMaxInputDim];
    for (int j = 0; j < d; ++j) q[j] = z[j] * block.inv_lengthscales(j);
    const double sf2 = block.hyper.signal_variance;
    internal::RbfVectorWide(q, block.points, n, sf2, k);
    Eigen::Map<const Vector> kv(k, n);
    const int num_out = static_cast<int>(block.outputs.size());
    for (int a = 0; a < num_out; ++a) {
      const int o = block.outputs[a];
      const double* alpha = block.alpha.col(a).data();
      if (mean != nullptr) {
        mean[o] = y_mean_(o) +
                  y_scale_(o) * kv.dot(Eigen::Map<const Vector>(alpha, n));
      }
      if (mean_jacobian != nullptr) {
        double* c = enqueue(block, o, q);
        for (int i = 0; i < n; ++i) c[i] = k[i] * alpha[i];
      }
    }
    if (variance == nullptr && variance_jacobian == nullptr) continue;
    Eigen::Map<Vector> vv(v, n);
    vv = kv;
    const double* factor = block.factor.data();
    const Eigen::Index ld = block.factor.rows();
    const double* inv_diag = block.inv_diag.data();
    internal::SolveLower(factor, ld, n, inv_diag, v);
    double latent = sf2 - vv.squaredNorm();
    if (latent < 0.0) latent = 0.0;  // round-off at the data
    const double var = latent + (options_.variance == GpVariance::kWithNoise
                                     ? block.hyper.noise_variance
                                     : 0.0);
    if (!std::isfinite(var)) return false;
    if (variance_jacobian != nullptr) {
      internal::SolveUpper(factor, ld, n, inv_diag, v);  // w = K^-1 k*
      double* c = enqueue(block, -1, q);
      for (int i = 0; i < n; ++i) c[i] = k[i] * v[i];
    }
    if (variance != nullptr) {
      for (int o : block.outputs) variance[o] = y_scale_(o) * y_scale_(o) * var;
    }
  }
  flush();
  return true;
}

bool GaussianProcess::PredictBatch(const Matrix& X, Matrix* mean,
                                   Matrix* variance) const {
  if (!fitted() || X.cols() != input_dim_) return false;
  const int b = static_cast<int>(X.rows()), n = num_points_, d = input_dim_;
  if (!internal::AllFinite(X.data(), X.size())) return false;
  if (mean) mean->resize(b, output_dim_);
  if (variance) variance->resize(b, output_dim_);
  if (b < 4) {
    // Too few inputs for blocked algebra to pay off.
    double xr[64], m[64], v[64];
    if (output_dim_ > 64 || d > 64) return false;
    for (int r = 0; r < b; ++r) {
      for (int j = 0; j < d; ++j) xr[j] = X(r, j);
      if (!Predict(xr, mean ? m : nullptr, variance ? v : nullptr, nullptr,
                   nullptr)) {
        return false;
      }
      for (int o = 0; o < output_dim_; ++o) {
        if (mean) (*mean)(r, o) = m[o];
        if (variance) (*variance)(r, o) = v[o];
      }
    }
    return true;
  }
  // Chunks of kBatchLanes inputs, one per vector lane (batch_internal.h).
  constexpr int kLanes = internal::kBatchLanes;
  const internal::BatchIsa isa = internal::BestBatchIsa();
  internal::Scratch scratch(kLanes * (n + d), 1);
  double* kr = scratch.vec(0);   // n x kLanes: k*, then v
  double* qz = kr + kLanes * n;  // d x kLanes: scaled inputs
  // The mean sums of every output of a block (on the stack up to 192
  // outputs, like the other buffers).
  internal::Scratch mean_scratch(kLanes * output_dim_, 1);
  double* mean_sum = mean_scratch.vec(0);
  double sum_sq[kLanes];
  const double noise_factor =
      options_.variance == GpVariance::kWithNoise ? 1.0 : 0.0;
  for (const Block& block : blocks_) {
    const int num_out = static_cast<int>(block.outputs.size());
    internal::BatchChunkArgs args;
    args.n = n;
    args.d = d;
    args.sf2 = block.hyper.signal_variance;
    args.points = block.points.data();
    args.pld = block.points.rows();
    args.factor = block.factor.data();
    args.ld = block.factor.rows();
    args.inv_diag = block.inv_diag.data();
    args.alpha = block.alpha.data();
    args.ald = block.alpha.rows();
    args.num_alpha = mean ? num_out : 0;
    args.variance = variance != nullptr;
    const double noise = noise_factor * block.hyper.noise_variance;
    for (int start = 0; start < b; start += kLanes) {
      const int len = std::min(kLanes, b - start);
      // Unused lanes repeat the first input: finite, and discarded.
      for (int j = 0; j < d; ++j) {
        const double scale = block.inv_lengthscales(j) / x_scale_(j);
        Eigen::Map<Vector> z(qz + j * kLanes, kLanes);
        z.head(len) =
            (X.col(j).segment(start, len).array() - x_mean_(j)) * scale;
        z.tail(kLanes - len).setConstant(z(0));
      }
      internal::PredictChunk(args, qz, kr, mean_sum, sum_sq, isa, len);
      // Locals, not args' fields or the members: the stores through the
      // output pointers could alias those, which were reloaded after every
      // store.
      const double sf2 = args.sf2;
      for (int a = 0; a < num_out; ++a) {
        const int o = block.outputs[a];
        const double y_mean = y_mean_(o), y_scale = y_scale_(o);
        if (mean) {
          double* out = mean->col(o).data() + start;
          const double* sums = mean_sum + a * kLanes;
          for (int c = 0; c < len; ++c) out[c] = y_mean + y_scale * sums[c];
        }
        if (variance) {
          double* out = variance->col(o).data() + start;
          const double s2 = y_scale * y_scale;
          // max(0, .): round-off at the data.
          for (int c = 0; c < len; ++c) {
            out[c] = (std::max(sf2 - sum_sq[c], 0.0) + noise) * s2;
          }
        }
      }
    }
  }
  return true;
}

bool GpLogMarginalLikelihood(const Matrix& Z, const Matrix& Y,
                             const GpHyperparameters& hyper, double* value,
                             Vector* gradient, std::string* error) {
  const int n = static_cast<int>(Z.rows()), d = static_cast<int>(Z.cols());
  const int p = static_cast<int>(Y.cols());
  std::string e;
  if (!hyper.IsValid(d, &e)) {
    if (error) *error = e;
    return false;
  }
  if (Y.rows() != n || n == 0) {
    if (error) {
      *error = "mismatched dimensions: Z has " + std::to_string(n) +
               " rows, Y has " + std::to_string(Y.rows());
    }
    return false;
  }
  const Vector& l = hyper.lengthscales;
  const bool ard = l.size() == d;
  Matrix p_scaled(d, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < d; ++j) p_scaled(j, i) = Z(i, j) / l(ard ? j : 0);
  }
  Matrix kf;
  KernelMatrix(p_scaled, n, hyper.signal_variance, &kf);
  Matrix k = kf;
  k.diagonal().array() += hyper.noise_variance;
  Eigen::LLT<Matrix> llt(k);
  if (llt.info() != Eigen::Success) {
    if (error) *error = "K + sn2 I is not positive definite";
    return false;
  }
  const Matrix alpha = llt.solve(Y);
  const double log_det = 2.0 * llt.matrixLLT().diagonal().array().log().sum();
  *value = -0.5 * Y.cwiseProduct(alpha).sum() - 0.5 * p * log_det -
           0.5 * p * n * kLog2Pi;
  if (!std::isfinite(*value)) {
    if (error) *error = "log marginal likelihood is not finite";
    return false;
  }
  if (gradient == nullptr) return true;
  // dLML/dtheta = 0.5 tr((alpha alpha^T - p K^-1) dK/dtheta).
  Matrix inner = alpha * alpha.transpose();
  inner -= p * llt.solve(Matrix::Identity(n, n));
  const int num_l = static_cast<int>(l.size());
  gradient->setZero(num_l + 2);
  const Matrix w = inner.cwiseProduct(kf);  // also dK/dlog sf2 weights
  (*gradient)(0) = 0.5 * w.sum();
  // The scaled inputs again, with d rounded up to a multiple of four rows
  // (zero), for the vectors of PairSquareSums.
  const int d_pad = (d + 3) & ~3;
  Matrix padded = Matrix::Zero(d_pad, n);
  padded.topRows(d) = p_scaled;
  Vector sums(d_pad);
  PairSquareSums(padded.data(), d_pad, n, w, sums.data());
  for (int j = 0; j < d; ++j) {
    // w is symmetric: the 0.5 cancels the pair count.
    (*gradient)(1 + (ard ? j : 0)) += sums(j);
  }
  (*gradient)(num_l + 1) = 0.5 * hyper.noise_variance * inner.trace();
  return true;
}

}  // namespace riskmpc
