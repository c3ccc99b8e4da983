// A weighted set of safety-loss samples at one stage: what a propagator
// produces and a risk measure consumes.
//
// Unscented points carry distinct mean and covariance weights (which may be
// negative); Monte Carlo samples carry equal weights 1/N in both. The centre
// is the sample at the predicted mean (UT point 0); Mean-MPC constrains it.
//
//   riskmpc::LossSamples s;
//   s.values = ...; s.mean_weights = ...; s.cov_weights = ...; s.center = 0;
//   double mu = s.Mean(), var = s.Variance();
#ifndef RISKMPC_PROPAGATION_LOSS_SAMPLES_H_
#define RISKMPC_PROPAGATION_LOSS_SAMPLES_H_

#include <Eigen/Core>
#include <string>

namespace riskmpc {

struct LossSamples {
  Eigen::VectorXd values;        // L_i
  Eigen::VectorXd mean_weights;  // W_m^(i), summing to 1
  Eigen::VectorXd cov_weights;   // W_c^(i)
  int center = 0;                // index of the sample at the predicted mean

  int size() const { return static_cast<int>(values.size()); }
  // sum_i W_m^(i) L_i (paper eq. 12).
  double Mean() const;
  // sum_i W_c^(i) (L_i - mean)^2 (paper eq. 13); may be slightly negative
  // for unscented weights with a negative centre weight.
  double Variance() const;
  // Checks sizes, finiteness and the index of the centre.
  bool IsValid(std::string* error) const;
};

}  // namespace riskmpc

#endif  // RISKMPC_PROPAGATION_LOSS_SAMPLES_H_
