// The CVaR of the weighted empirical law of a loss sample set, smoothed so
// that it is continuously differentiable in the sample values: the kernel
// of cvar_empirical and of the exact Wasserstein DR-CVaR measures.
//
// Rockafellar-Uryasev: CVaR_eps(P) = min_z z + E[(L - z)^+] / (1 - eps).
// Here (x)^+ is replaced by the quadratic smoothing
//   p_h(x) = 0 (x <= -h/2),  (x + h/2)^2 / (2h) (|x| < h/2),  x (x >= h/2),
// so that 0 <= p_h(x) - x^+ <= h/8 and, minimising over z on both sides,
//   0 <= SmoothedEmpiricalCvar - CVaR_eps(P) <= h / (8 (1 - eps)):
// the smoothed value is a conservative over-estimate. Its gradient is
// w_i * p_h'(L_i - z*) / (1 - eps) (envelope theorem), Lipschitz with
// constant 1 / (h (1 - eps)); it sums to 1 (translation equivariance).
//
// The law puts mass max(W_m^(i), 0) / sum_j max(W_m^(j), 0) on L_i: Monte
// Carlo sets keep their equal weights, unscented sets with a negative centre
// weight use their outer points only (a negative mass is no law).
//
// The minimiser is found exactly by sorting the samples once and sweeping
// the 2n breakpoints of the piecewise-linear optimality condition:
// O(n log n), no allocation once a thread's scratch buffer has grown.
//
//   Eigen::VectorXd grad;
//   double cvar = riskmpc::SmoothedEmpiricalCvar(samples, 0.95, 1e-3, &grad);
#ifndef RISKMPC_RISK_SMOOTHED_CVAR_H_
#define RISKMPC_RISK_SMOOTHED_CVAR_H_

#include <Eigen/Core>

#include "riskmpc/propagation/loss_samples.h"

namespace riskmpc {

// epsilon in (0, 1), smoothing width h > 0 (loss units). When gradient is
// not null it is resized to samples.size() and receives d value / d L_i.
double SmoothedEmpiricalCvar(const LossSamples& samples, double epsilon,
                             double h, Eigen::VectorXd* gradient);

}  // namespace riskmpc

#endif  // RISKMPC_RISK_SMOOTHED_CVAR_H_
