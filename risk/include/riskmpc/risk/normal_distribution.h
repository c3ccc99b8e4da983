// The standard normal density, distribution function and quantile, used by
// the Gaussian closed forms (var_gaussian, cvar_gaussian) and their tests.
//
//   double z = riskmpc::NormalQuantile(0.95);              // 1.6449
//   double c = riskmpc::NormalPdf(z) / (1.0 - 0.95);       // 2.0627
#ifndef RISKMPC_RISK_NORMAL_DISTRIBUTION_H_
#define RISKMPC_RISK_NORMAL_DISTRIBUTION_H_

namespace riskmpc {

// phi(x) = exp(-x^2 / 2) / sqrt(2 pi).
double NormalPdf(double x);
// Phi(x), accurate in both tails (through erfc).
double NormalCdf(double x);
// Phi^-1(p) for p in (0, 1) to about machine precision; NaN outside.
double NormalQuantile(double p);

}  // namespace riskmpc

#endif  // RISKMPC_RISK_NORMAL_DISTRIBUTION_H_
