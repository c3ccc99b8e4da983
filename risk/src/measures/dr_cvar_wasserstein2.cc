// dr_cvar_wasserstein2: the worst-case CVaR over the type-2 Wasserstein ball
// of radius theta around the empirical law P of the samples. On the line the
// worst case moves the worst (1 - eps) share up by theta / sqrt(1 - eps)
// (transport cost sqrt((1 - eps) delta^2) = theta), so the value is CVaR(P) +
// theta / sqrt(1 - eps): the quantity paper eq. (14) bounds from the moments
// alone. CVaR(P) is the smoothed empirical one.
#include <cmath>

#include "measures/builtin_measures.h"
#include "riskmpc/risk/smoothed_cvar.h"

namespace riskmpc {
namespace internal {
namespace {

class DrCvarWasserstein2Risk final : public RiskMeasure {
 public:
  explicit DrCvarWasserstein2Risk(const RiskOptions& o)
      : epsilon_(o.epsilon),
        smoothing_(o.cvar_smoothing),
        offset_(o.theta / std::sqrt(1.0 - o.epsilon)) {}
  std::string name() const override { return "dr_cvar_wasserstein2"; }
  double Evaluate(const LossSamples& samples,
                  Eigen::VectorXd* gradient) const override {
    CheckLossSamplesOrDie(samples, "dr_cvar_wasserstein2");
    return SmoothedEmpiricalCvar(samples, epsilon_, smoothing_, gradient) +
           offset_;
  }
  RiskMeasureProperties properties() const override {
    return {/*monotone=*/true, /*positively_homogeneous=*/true};
  }

 private:
  double epsilon_;
  double smoothing_;
  double offset_;
};

}  // namespace

std::unique_ptr<RiskMeasure> NewDrCvarWasserstein2Risk(
    const RiskOptions& options) {
  return std::make_unique<DrCvarWasserstein2Risk>(options);
}

}  // namespace internal
}  // namespace riskmpc
