// cvar_empirical: the CVaR of the weighted empirical law of the samples,
// smoothed (see riskmpc/risk/smoothed_cvar.h for the smoothing and its
// bound h / (8 (1 - eps))).
#include "measures/builtin_measures.h"
#include "riskmpc/risk/smoothed_cvar.h"

namespace riskmpc {
namespace internal {
namespace {

class CvarEmpiricalRisk final : public RiskMeasure {
 public:
  explicit CvarEmpiricalRisk(const RiskOptions& o)
      : epsilon_(o.epsilon), smoothing_(o.cvar_smoothing) {}
  std::string name() const override { return "cvar_empirical"; }
  double Evaluate(const LossSamples& samples,
                  Eigen::VectorXd* gradient) const override {
    CheckLossSamplesOrDie(samples, "cvar_empirical");
    return SmoothedEmpiricalCvar(samples, epsilon_, smoothing_, gradient);
  }
  RiskMeasureProperties properties() const override {
    return {/*monotone=*/true, /*positively_homogeneous=*/true};
  }

 private:
  double epsilon_;
  double smoothing_;
};

}  // namespace

std::unique_ptr<RiskMeasure> NewCvarEmpiricalRisk(const RiskOptions& options) {
  return std::make_unique<CvarEmpiricalRisk>(options);
}

}  // namespace internal
}  // namespace riskmpc
