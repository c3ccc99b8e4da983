// dr_cvar_wasserstein1: the worst-case CVaR over the type-1 Wasserstein ball
// of radius theta around the empirical law P of the samples. On the line the
// worst case moves the worst (1 - eps) share up by theta / (1 - eps), so the
// value is CVaR(P) + theta / (1 - eps); CVaR(P) is the smoothed empirical one.
#include "measures/builtin_measures.h"
#include "riskmpc/risk/smoothed_cvar.h"

namespace riskmpc {
namespace internal {
namespace {

class DrCvarWasserstein1Risk final : public RiskMeasure {
 public:
  explicit DrCvarWasserstein1Risk(const RiskOptions& o)
      : epsilon_(o.epsilon),
        smoothing_(o.cvar_smoothing),
        offset_(o.theta / (1.0 - o.epsilon)) {}
  std::string name() const override { return "dr_cvar_wasserstein1"; }
  double Evaluate(const LossSamples& samples,
                  Eigen::VectorXd* gradient) const override {
    CheckLossSamplesOrDie(samples, "dr_cvar_wasserstein1");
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

std::unique_ptr<RiskMeasure> NewDrCvarWasserstein1Risk(
    const RiskOptions& options) {
  return std::make_unique<DrCvarWasserstein1Risk>(options);
}

}  // namespace internal
}  // namespace riskmpc
