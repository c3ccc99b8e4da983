#include "riskmpc/propagation/propagator.h"

#include <mutex>

#include "propagation_internal.h"
#include "riskmpc/core/registry.h"
#include "riskmpc/propagation/unscented_transform.h"

namespace riskmpc {
namespace {

using PropagatorRegistry = Registry<Propagator, PropagatorOptions>;

void RegisterBuiltins() {
  static std::once_flag once;
  std::call_once(once, [] {
    PropagatorRegistry::Register("ut", NewUnscentedPropagator);
    PropagatorRegistry::Register("linearization", NewLinearizationPropagator);
    PropagatorRegistry::Register("montecarlo", NewMonteCarloPropagator);
  });
}

}  // namespace

bool PropagatorOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = "PropagatorOptions." + m;
    return false;
  };
  if (ut_point_set != "scaled" && ut_point_set != "symmetric" &&
      ut_point_set != "cubature") {
    return fail("ut_point_set must be scaled, symmetric or cubature, got '" +
                ut_point_set + "'");
  }
  if (!(ut_alpha > 0.0)) {
    return fail("ut_alpha must be > 0, got " + std::to_string(ut_alpha));
  }
  // The ego state (n = 4) and the joint loss state (n = 8) both need valid
  // weights.
  const UnscentedTransform::Options ut = internal::UnscentedOptionsFrom(*this);
  for (int n : {4, 8}) {
    std::string why;
    if (!ut.IsValid(n, &why)) {
      return fail("ut_* do not give valid weights for n = " +
                  std::to_string(n) + ": " + why);
    }
  }
  if (mc_particles < 2) {
    return fail("mc_particles must be >= 2, got " +
                std::to_string(mc_particles));
  }
  return true;
}

std::unique_ptr<Propagator> CreatePropagator(const std::string& name,
                                             const PropagatorOptions& options,
                                             std::string* error) {
  RegisterBuiltins();
  if (!options.IsValid(error)) return nullptr;
  return PropagatorRegistry::Create(name, options, error);
}

bool RegisterPropagator(const std::string& name, PropagatorFactory factory) {
  RegisterBuiltins();
  return PropagatorRegistry::Register(name, std::move(factory));
}

std::vector<std::string> PropagatorNames() {
  RegisterBuiltins();
  return PropagatorRegistry::Names();
}

}  // namespace riskmpc
