// The shared shape of the closed-form measures rho = mu + c sigma + d, with
// mu and the smooth sigma from ComputeLossMoments. Subclasses only name
// themselves and supply c and d.
#ifndef RISKMPC_RISK_SRC_MEASURES_MEAN_SIGMA_MEASURE_H_
#define RISKMPC_RISK_SRC_MEASURES_MEAN_SIGMA_MEASURE_H_

#include "riskmpc/risk/risk_measure.h"

namespace riskmpc {
namespace internal {

class MeanSigmaMeasure : public RiskMeasure {
 public:
  double Evaluate(const LossSamples& samples,
                  Eigen::VectorXd* gradient) const override;

 protected:
  MeanSigmaMeasure(const char* name, double sigma_coefficient, double offset,
                   double sigma_smoothing);

 private:
  const char* name_;
  double sigma_coefficient_;
  double offset_;
  double sigma_smoothing_;
};

}  // namespace internal
}  // namespace riskmpc

#endif  // RISKMPC_RISK_SRC_MEASURES_MEAN_SIGMA_MEASURE_H_
