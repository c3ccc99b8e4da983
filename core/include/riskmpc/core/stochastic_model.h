// A learned model with independent Gaussian outputs: mean(x) and variance(x),
// each with an optional Jacobian. Gaussian processes implement it (learning/);
// propagators consume it (propagation/), so neither depends on the other.
//
//   const riskmpc::StochasticModel& g = ...;   // e.g. the ego residual GP
//   double mean[4], var[4], dmean[4 * 6];
//   g.Predict(xu, mean, var, dmean, nullptr);
#ifndef RISKMPC_CORE_STOCHASTIC_MODEL_H_
#define RISKMPC_CORE_STOCHASTIC_MODEL_H_

namespace riskmpc {

class StochasticModel {
 public:
  virtual ~StochasticModel() = default;
  virtual int NumInputs() const = 0;
  virtual int NumOutputs() const = 0;
  // mean and variance have NumOutputs() entries; the Jacobians, when not
  // null, are NumOutputs() x NumInputs() in row-major order. Any output
  // pointer may be null. variance is the predictive variance of each output
  // (outputs are independent). Returns false on numerical failure.
  virtual bool Predict(const double* x, double* mean, double* variance,
                       double* mean_jacobian,
                       double* variance_jacobian) const = 0;
};

}  // namespace riskmpc

#endif  // RISKMPC_CORE_STOCHASTIC_MODEL_H_
