#include "riskmpc/risk/risk_measure.h"

#include <cmath>
#include <mutex>

#include "riskmpc/core/registry.h"

namespace riskmpc {
namespace {

using RiskRegistry = Registry<RiskMeasure, RiskOptions>;

void RegisterBuiltins() {
  static std::once_flag once;
  std::call_once(once, [] {
    // Built-in risk measures register here.
  });
}

}  // namespace

bool RiskOptions::IsValid(std::string* error) const {
  if (!(epsilon > 0.0 && epsilon < 1.0)) {
    if (error) *error = "RiskOptions.epsilon must be in (0, 1), got " +
                        std::to_string(epsilon);
    return false;
  }
  if (!(theta >= 0.0) || !std::isfinite(theta)) {
    if (error) *error = "RiskOptions.theta must be >= 0, got " +
                        std::to_string(theta);
    return false;
  }
  return true;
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
