// cvar_gaussian: mu + sigma phi(Phi^-1(eps)) / (1 - eps), the CVaR of a
// Gaussian loss with the sample mean and variance (2.0627 sigma at 0.95).
#include "measures/builtin_measures.h"
#include "measures/mean_sigma_measure.h"
#include "riskmpc/risk/normal_distribution.h"

namespace riskmpc {
namespace internal {
namespace {

class CvarGaussianRisk final : public MeanSigmaMeasure {
 public:
  explicit CvarGaussianRisk(const RiskOptions& o)
      : MeanSigmaMeasure(
            "cvar_gaussian",
            NormalPdf(NormalQuantile(o.epsilon)) / (1.0 - o.epsilon), 0.0,
            o.sigma_smoothing) {}
  std::string name() const override { return "cvar_gaussian"; }
  RiskMeasureProperties properties() const override {
    return {/*monotone=*/false, /*positively_homogeneous=*/true};
  }
};

}  // namespace

std::unique_ptr<RiskMeasure> NewCvarGaussianRisk(const RiskOptions& options) {
  return std::make_unique<CvarGaussianRisk>(options);
}

}  // namespace internal
}  // namespace riskmpc
