// expected: the weighted mean sum_i W_m^(i) L_i of the loss samples (paper
// eq. 12), the risk-neutral measure.
#include "measures/builtin_measures.h"

namespace riskmpc {
namespace internal {
namespace {

class ExpectedRisk final : public RiskMeasure {
 public:
  explicit ExpectedRisk(const RiskOptions&) {}
  std::string name() const override { return "expected"; }
  double Evaluate(const LossSamples& samples,
                  Eigen::VectorXd* gradient) const override {
    CheckLossSamplesOrDie(samples, "expected");
    if (gradient != nullptr) *gradient = samples.mean_weights;
    return samples.mean_weights.dot(samples.values);
  }
  RiskMeasureProperties properties() const override {
    return {/*monotone=*/true, /*positively_homogeneous=*/true};
  }
};

}  // namespace

std::unique_ptr<RiskMeasure> NewExpectedRisk(const RiskOptions& options) {
  return std::make_unique<ExpectedRisk>(options);
}

}  // namespace internal
}  // namespace riskmpc
