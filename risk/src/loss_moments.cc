#include "riskmpc/risk/loss_moments.h"

#include <cmath>

namespace riskmpc {

double SmoothSigma(double variance, double s, double* d_sigma_d_variance) {
  const double s2 = s * s;
  const double root = std::sqrt(variance * variance + s2 * s2);
  // For v < 0 the sum v + root cancels; the identity
  // v + sqrt(v^2 + s^4) = s^4 / (sqrt(v^2 + s^4) - v) keeps it accurate.
  const double smooth_max = variance >= 0.0 ? 0.5 * (variance + root)
                                            : 0.5 * s2 * s2 / (root - variance);
  const double sigma = std::sqrt(smooth_max);
  if (d_sigma_d_variance != nullptr) {
    // d smooth_max / d v = (1 + v / root) / 2 = smooth_max / root.
    *d_sigma_d_variance = (smooth_max / root) / (2.0 * sigma);
  }
  return sigma;
}

LossMoments ComputeLossMoments(const LossSamples& samples,
                               double sigma_smoothing) {
  LossMoments m;
  const int n = samples.size();
  const double* values = samples.values.data();
  const double* wm = samples.mean_weights.data();
  const double* wc = samples.cov_weights.data();
  double mean = 0.0;
  for (int i = 0; i < n; ++i) mean += wm[i] * values[i];
  double first = 0.0, second = 0.0;
  for (int i = 0; i < n; ++i) {
    const double d = values[i] - mean;
    first += wc[i] * d;
    second += wc[i] * d * d;
  }
  m.mean = mean;
  m.variance = second;
  m.first_central_moment = first;
  m.sigma = SmoothSigma(second, sigma_smoothing, &m.d_sigma_d_variance);
  return m;
}

void LossMoments::Gradient(const LossSamples& samples, double a, double b,
                           Eigen::VectorXd* gradient) const {
  const int n = samples.size();
  if (gradient->size() != n) gradient->resize(n);
  const double* values = samples.values.data();
  const double* wm = samples.mean_weights.data();
  const double* wc = samples.cov_weights.data();
  // d v / d L_j = 2 W_c^(j) (L_j - mean) - 2 W_m^(j) sum_i W_c^(i) (L_i -
  // mean).
  const double bs = b * d_sigma_d_variance;
  double* g = gradient->data();
  for (int j = 0; j < n; ++j) {
    g[j] =
        a * wm[j] +
        bs * 2.0 * (wc[j] * (values[j] - mean) - wm[j] * first_central_moment);
  }
}

}  // namespace riskmpc
