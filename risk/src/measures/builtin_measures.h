// Factories of the built-in risk measures, registered by name in
// risk_measure.cc. Each implementation is one final class in its own file,
// except the two Wasserstein measures, which share one
// (dr_cvar_wasserstein.cc).
#ifndef RISKMPC_RISK_SRC_MEASURES_BUILTIN_MEASURES_H_
#define RISKMPC_RISK_SRC_MEASURES_BUILTIN_MEASURES_H_

#include <memory>

#include "riskmpc/risk/risk_measure.h"

namespace riskmpc {
namespace internal {

std::unique_ptr<RiskMeasure> NewMeanRisk(const RiskOptions& options);
std::unique_ptr<RiskMeasure> NewExpectedRisk(const RiskOptions& options);
std::unique_ptr<RiskMeasure> NewVarGaussianRisk(const RiskOptions& options);
std::unique_ptr<RiskMeasure> NewCvarGaussianRisk(const RiskOptions& options);
std::unique_ptr<RiskMeasure> NewCvarMomentRisk(const RiskOptions& options);
std::unique_ptr<RiskMeasure> NewDrCvarBoundRisk(const RiskOptions& options);
std::unique_ptr<RiskMeasure> NewCvarEmpiricalRisk(const RiskOptions& options);
std::unique_ptr<RiskMeasure> NewDrCvarWasserstein1Risk(
    const RiskOptions& options);
std::unique_ptr<RiskMeasure> NewDrCvarWasserstein2Risk(
    const RiskOptions& options);

}  // namespace internal
}  // namespace riskmpc

#endif  // RISKMPC_RISK_SRC_MEASURES_BUILTIN_MEASURES_H_
