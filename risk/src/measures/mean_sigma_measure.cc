#include "measures/mean_sigma_measure.h"

#include "riskmpc/risk/loss_moments.h"

namespace riskmpc {
namespace internal {

MeanSigmaMeasure::MeanSigmaMeasure(const char* name, double sigma_coefficient,
                                   double offset, double sigma_smoothing)
    : name_(name),
      sigma_coefficient_(sigma_coefficient),
      offset_(offset),
      sigma_smoothing_(sigma_smoothing) {}

double MeanSigmaMeasure::Evaluate(const LossSamples& samples,
                                  Eigen::VectorXd* gradient) const {
  CheckLossSamplesOrDie(samples, name_);
  const LossMoments m = ComputeLossMoments(samples, sigma_smoothing_);
  if (gradient != nullptr)
    m.Gradient(samples, 1.0, sigma_coefficient_, gradient);
  return m.mean + sigma_coefficient_ * m.sigma + offset_;
}

}  // namespace internal
}  // namespace riskmpc
