// Tutorial 1 (docs/tutorials/add_risk_measure.md): a new risk measure in one
// file, through the autodiff adapter, registered with one line.
//
// The entropic risk t log E[exp(L / t)] of a Gaussian loss L ~ N(mu, s^2) is
// mu + s^2 / (2 t): a mean-variance trade-off whose risk aversion 1 / t has
// the units 1 / m^2 of the inverse safety loss. Written for any weighted
// sample set (unscented points, Monte Carlo particles) through the sample
// mean and variance of eqs. (12)-(13). It is translation equivariant, smooth
// at zero variance (no square root), neither monotone nor homogeneous.
#include "riskmpc/risk/autodiff_risk_measure.h"

namespace {

struct GaussianEntropic {
  // t = 2 m^2: a standard deviation of 2 m^2 of loss costs 1 m^2.
  explicit GaussianEntropic(const riskmpc::RiskOptions& /*options*/) {}

  template <typename T>
  T operator()(const riskmpc::LossSamples& s, const T* values) const {
    T mean(0.0);
    for (int i = 0; i < s.size(); ++i) mean += s.mean_weights[i] * values[i];
    T variance(0.0);
    for (int i = 0; i < s.size(); ++i) {
      variance += s.cov_weights[i] * (values[i] - mean) * (values[i] - mean);
    }
    return mean + variance / (2.0 * kTemperature);
  }

  static constexpr double kTemperature = 2.0;  // t [m^2]
};

}  // namespace

// The one registration line: name, functor, {monotone, homogeneous}.
RISKMPC_REGISTER_AUTODIFF_RISK_MEASURE("gaussian_entropic", GaussianEntropic,
                                       false, false);
