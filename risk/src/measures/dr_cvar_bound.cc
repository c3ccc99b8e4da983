// dr_cvar_bound: mu + gamma sigma + theta sqrt(1 + gamma^2), gamma =
// sqrt(eps / (1 - eps)): paper eq. (14), the moment-based upper bound of the
// worst-case CVaR over the type-2 Wasserstein ball of radius theta
// (DR-UT-MPC). Note sqrt(1 + gamma^2) = 1 / sqrt(1 - eps).
#include <cmath>

#include "measures/builtin_measures.h"
#include "measures/mean_sigma_measure.h"

namespace riskmpc {
namespace internal {
namespace {

double Gamma(double eps) { return std::sqrt(eps / (1.0 - eps)); }

class DrCvarBoundRisk final : public MeanSigmaMeasure {
 public:
  explicit DrCvarBoundRisk(const RiskOptions& o)
      : MeanSigmaMeasure(
            "dr_cvar_bound", Gamma(o.epsilon),
            o.theta * std::sqrt(1.0 + Gamma(o.epsilon) * Gamma(o.epsilon)),
            o.sigma_smoothing),
        homogeneous_(o.theta == 0.0) {}
  std::string name() const override { return "dr_cvar_bound"; }
  // The theta term does not scale with the loss: homogeneous only without it.
  RiskMeasureProperties properties() const override {
    return {/*monotone=*/false, /*positively_homogeneous=*/homogeneous_};
  }

 private:
  bool homogeneous_;
};

}  // namespace

std::unique_ptr<RiskMeasure> NewDrCvarBoundRisk(const RiskOptions& options) {
  return std::make_unique<DrCvarBoundRisk>(options);
}

}  // namespace internal
}  // namespace riskmpc
