#include "riskmpc/risk/risk_measure.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <sstream>

#include "measures/builtin_measures.h"
#include "riskmpc/core/registry.h"

namespace riskmpc {
namespace {

using RiskRegistry = Registry<RiskMeasure, RiskOptions>;

void RegisterBuiltins() {
  static std::once_flag once;
  std::call_once(once, [] {
    RiskRegistry::Register("mean", internal::NewMeanRisk);
    RiskRegistry::Register("expected", internal::NewExpectedRisk);
    RiskRegistry::Register("var_gaussian", internal::NewVarGaussianRisk);
    RiskRegistry::Register("cvar_gaussian", internal::NewCvarGaussianRisk);
    RiskRegistry::Register("cvar_moment", internal::NewCvarMomentRisk);
    RiskRegistry::Register("dr_cvar_bound", internal::NewDrCvarBoundRisk);
    RiskRegistry::Register("cvar_empirical", internal::NewCvarEmpiricalRisk);
    RiskRegistry::Register("dr_cvar_wasserstein1",
                           internal::NewDrCvarWasserstein1Risk);
    RiskRegistry::Register("dr_cvar_wasserstein2",
                           internal::NewDrCvarWasserstein2Risk);
  });
}

// Full precision, so that a rejected value reads as what was passed.
std::string Format(double value) {
  std::ostringstream s;
  s.precision(17);
  s << value;
  return s.str();
}

}  // namespace

bool RiskOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* field, const char* rule, double value) {
    if (error) {
      *error = std::string("RiskOptions.") + field + " must be " + rule +
               ", got " + Format(value);
    }
    return false;
  };
  if (!(epsilon > 0.0 && epsilon < 1.0)) {
    return fail("epsilon", "in (0, 1)", epsilon);
  }
  if (!(theta >= 0.0) || !std::isfinite(theta)) {
    return fail("theta", ">= 0 and finite", theta);
  }
  if (!(sigma_smoothing > 0.0) || !std::isfinite(sigma_smoothing)) {
    return fail("sigma_smoothing", "> 0 and finite", sigma_smoothing);
  }
  if (!(cvar_smoothing > 0.0) || !std::isfinite(cvar_smoothing)) {
    return fail("cvar_smoothing", "> 0 and finite", cvar_smoothing);
  }
  return true;
}

void CheckLossSamplesOrDie(const LossSamples& samples, const char* measure) {
  const int n = samples.size();
  if (n > 0 && samples.mean_weights.size() == n &&
      samples.cov_weights.size() == n && samples.center >= 0 &&
      samples.center < n) {
    return;
  }
  std::fprintf(stderr,
               "riskmpc: risk measure '%s' got %d sample values with %d mean "
               "weights, %d covariance weights and centre %d\n",
               measure, n, static_cast<int>(samples.mean_weights.size()),
               static_cast<int>(samples.cov_weights.size()), samples.center);
  std::abort();
}

std::unique_ptr<RiskMeasure> CreateRiskMeasure(const std::string& name,
                                               const RiskOptions& options,
                                               std::string* error) {
  RegisterBuiltins();
  if (!options.IsValid(error)) return nullptr;
  return RiskRegistry::Create(name, options, error);
}

bool RegisterRiskMeasure(const std::string& name, RiskMeasureFactory factory) {
  RegisterBuiltins();
  return RiskRegistry::Register(name, std::move(factory));
}

std::vector<std::string> RiskMeasureNames() {
  RegisterBuiltins();
  return RiskRegistry::Names();
}

}  // namespace riskmpc
