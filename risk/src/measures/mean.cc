// mean: the loss at the centre sample, i.e. the constraint evaluated at the
// predicted mean (Mean-MPC).
#include "measures/builtin_measures.h"

namespace riskmpc {
namespace internal {
namespace {

class MeanRisk final : public RiskMeasure {
 public:
  explicit MeanRisk(const RiskOptions&) {}
  std::string name() const override { return "mean"; }
  double Evaluate(const LossSamples& samples,
                  Eigen::VectorXd* gradient) const override {
    CheckLossSamplesOrDie(samples, "mean");
    if (gradient != nullptr) {
      gradient->setZero(samples.size());
      (*gradient)[samples.center] = 1.0;
    }
    return samples.values[samples.center];
  }
  RiskMeasureProperties properties() const override {
    return {/*monotone=*/true, /*positively_homogeneous=*/true};
  }
};

}  // namespace

std::unique_ptr<RiskMeasure> NewMeanRisk(const RiskOptions& options) {
  return std::make_unique<MeanRisk>(options);
}

}  // namespace internal
}  // namespace riskmpc
