// Mean and smooth standard deviation of a weighted loss sample set, with
// their gradients: the one piece of code behind every closed-form
// mean-sigma measure (var_gaussian, cvar_gaussian, cvar_moment,
// dr_cvar_bound).
//
// Unscented weights with a large negative centre weight (alpha = 1e-2 gives
// W_0 of about -9999 for n = 4) make the variance a difference of large
// terms, so it can come out slightly negative; stage 0 has variance exactly
// zero. SmoothSigma is differentiable everywhere, including there.
//
//   riskmpc::LossMoments m = riskmpc::ComputeLossMoments(samples, 1e-3);
//   double rho = m.mean + 2.0 * m.sigma;
//   Eigen::VectorXd grad;
//   m.Gradient(samples, 1.0, 2.0, &grad);  // d rho / d L
#ifndef RISKMPC_RISK_LOSS_MOMENTS_H_
#define RISKMPC_RISK_LOSS_MOMENTS_H_

#include <Eigen/Core>

#include "riskmpc/propagation/loss_samples.h"

namespace riskmpc {

// sigma_s(v) = sqrt((v + sqrt(v^2 + s^4)) / 2): the square root of a smooth
// maximum of v and 0. For s > 0 it is smooth in v, equals s / sqrt(2) at
// v = 0, tends to 0 for v -> -inf, and 0 < sigma_s(v) - sqrt(max(v, 0)) <=
// s / sqrt(2) (the worst case is v = 0; for v >> s^2 the error is about
// s^4 / (8 v^1.5)). Writes d sigma / d v when the pointer is not null.
double SmoothSigma(double variance, double s, double* d_sigma_d_variance);

struct LossMoments {
  double mean = 0.0;      // sum_i W_m^(i) L_i
  double variance = 0.0;  // sum_i W_c^(i) (L_i - mean)^2, may be < 0
  double sigma = 0.0;     // SmoothSigma(variance, s)
  double d_sigma_d_variance = 0.0;
  // sum_i W_c^(i) (L_i - mean): enters d variance / d L through the mean.
  double first_central_moment = 0.0;

  // gradient = a * d mean / d L + b * d sigma / d L, in O(n) and without
  // allocation once *gradient has samples.size() entries.
  void Gradient(const LossSamples& samples, double a, double b,
                Eigen::VectorXd* gradient) const;
};

LossMoments ComputeLossMoments(const LossSamples& samples,
                               double sigma_smoothing);

}  // namespace riskmpc

#endif  // RISKMPC_RISK_LOSS_MOMENTS_H_
