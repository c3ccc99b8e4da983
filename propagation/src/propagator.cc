#include "riskmpc/propagation/propagator.h"

#include <mutex>

#include "riskmpc/core/registry.h"

namespace riskmpc {
namespace {

using PropagatorRegistry = Registry<Propagator, PropagatorOptions>;

void RegisterBuiltins() {
  static std::once_flag once;
  std::call_once(once, [] {
    // Built-in propagators register here.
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
  if (!(ut_alpha > 0.0)) return fail("ut_alpha must be > 0");
  if (mc_particles < 2) return fail("mc_particles must be >= 2");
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
