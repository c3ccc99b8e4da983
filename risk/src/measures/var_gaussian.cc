// var_gaussian: mu + Phi^-1(eps) sigma, the eps-quantile of a Gaussian loss
// with the sample mean and variance (a Gaussian chance constraint).
#include "measures/builtin_measures.h"
#include "measures/mean_sigma_measure.h"
#include "riskmpc/risk/normal_distribution.h"

namespace riskmpc {
namespace internal {
namespace {

class VarGaussianRisk final : public MeanSigmaMeasure {
 public:
  explicit VarGaussianRisk(const RiskOptions& o)
      : MeanSigmaMeasure("var_gaussian", NormalQuantile(o.epsilon), 0.0,
                         o.sigma_smoothing) {}
  std::string name() const override { return "var_gaussian"; }
  RiskMeasureProperties properties() const override {
    return {/*monotone=*/false, /*positively_homogeneous=*/true};
  }
};

}  // namespace

std::unique_ptr<RiskMeasure> NewVarGaussianRisk(const RiskOptions& options) {
  return std::make_unique<VarGaussianRisk>(options);
}

}  // namespace internal
}  // namespace riskmpc
