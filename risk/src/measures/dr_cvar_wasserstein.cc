// dr_cvar_wasserstein1 and dr_cvar_wasserstein2: the worst-case CVaR over the
// type-1 and type-2 Wasserstein balls of radius theta around the empirical
// law P of the samples. On the line the worst case moves the worst (1 - eps)
// share up by a fixed amount, so the value is CVaR(P) + offset, with CVaR(P)
// the smoothed empirical one:
//   type 1: offset theta / (1 - eps);
//   type 2: offset theta / sqrt(1 - eps) (transport cost
//           sqrt((1 - eps) delta^2) = theta), the quantity paper eq. (14)
//           bounds from the moments alone.
// The two differ only in that offset, so one class serves both.
#include <cmath>

#include "measures/builtin_measures.h"
#include "riskmpc/risk/smoothed_cvar.h"

namespace riskmpc {
namespace internal {
namespace {

class DrCvarWassersteinRisk final : public RiskMeasure {
 public:
  DrCvarWassersteinRisk(const char* name, const RiskOptions& o, double offset)
      : name_(name),
        epsilon_(o.epsilon),
        smoothing_(o.cvar_smoothing),
        offset_(offset),
        homogeneous_(o.theta == 0.0) {}
  std::string name() const override { return name_; }
  double Evaluate(const LossSamples& samples,
                  Eigen::VectorXd* gradient) const override {
    CheckLossSamplesOrDie(samples, name_);
    return SmoothedEmpiricalCvar(samples, epsilon_, smoothing_, gradient) +
           offset_;
  }
  // The offset does not scale with the loss: homogeneous only without it.
  RiskMeasureProperties properties() const override {
    return {/*monotone=*/true, /*positively_homogeneous=*/homogeneous_};
  }

 private:
  const char* name_;
  double epsilon_;
  double smoothing_;
  double offset_;
  bool homogeneous_;
};

}  // namespace

std::unique_ptr<RiskMeasure> NewDrCvarWasserstein1Risk(const RiskOptions& o) {
  return std::make_unique<DrCvarWassersteinRisk>("dr_cvar_wasserstein1", o,
                                                 o.theta / (1.0 - o.epsilon));
}

std::unique_ptr<RiskMeasure> NewDrCvarWasserstein2Risk(const RiskOptions& o) {
  return std::make_unique<DrCvarWassersteinRisk>(
      "dr_cvar_wasserstein2", o, o.theta / std::sqrt(1.0 - o.epsilon));
}

}  // namespace internal
}  // namespace riskmpc
