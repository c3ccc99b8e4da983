// cvar_moment: mu + sqrt(eps / (1 - eps)) sigma, the worst-case CVaR over all
// laws with the sample mean and variance; the bound of paper eq. (14) with
// theta = 0 (CVaR-MPC).
#include <cmath>

#include "measures/builtin_measures.h"
#include "measures/mean_sigma_measure.h"

namespace riskmpc {
namespace internal {
namespace {

class CvarMomentRisk final : public MeanSigmaMeasure {
 public:
  explicit CvarMomentRisk(const RiskOptions& o)
      : MeanSigmaMeasure("cvar_moment",
                         std::sqrt(o.epsilon / (1.0 - o.epsilon)), 0.0,
                         o.sigma_smoothing) {}
  std::string name() const override { return "cvar_moment"; }
  RiskMeasureProperties properties() const override {
    return {/*monotone=*/false, /*positively_homogeneous=*/true};
  }
};

}  // namespace

std::unique_ptr<RiskMeasure> NewCvarMomentRisk(const RiskOptions& options) {
  return std::make_unique<CvarMomentRisk>(options);
}

}  // namespace internal
}  // namespace riskmpc
