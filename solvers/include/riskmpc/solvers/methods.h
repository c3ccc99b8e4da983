// Methods: named presets of the paper ("vanilla-mpc", "mean-mpc",
// "cvar-mpc", "dr-ut-mpc") and any combination "propagation/risk/solver"
// (e.g. "montecarlo/cvar_empirical/ceres_al"), turned into closed-loop
// controllers.
//
//   riskmpc::MethodSpec spec;
//   std::string error;
//   if (!riskmpc::ParseMethod("dr-ut-mpc", &spec, &error)) { ... }
//   std::unique_ptr<riskmpc::Controller> c =
//       riskmpc::CreateController(spec, &error);
#ifndef RISKMPC_SOLVERS_METHODS_H_
#define RISKMPC_SOLVERS_METHODS_H_

#include <memory>
#include <string>
#include <vector>

#include "riskmpc/core/controller.h"

namespace riskmpc {

struct MethodSpec {
  std::string name;         // as given: preset name or the combination
  std::string propagation;  // "ut", "linearization", "montecarlo", ...
  std::string risk;         // "mean", "cvar_moment", "dr_cvar_bound", ...
  std::string solver;       // "ceres_penalty", "ceres_al", "ipopt", ...
  bool learning = true;     // GP models (false: nominal model only)
  double epsilon = 0.95;
  double theta = 0.1;
};

// Accepts a preset name or "propagation/risk/solver"; checks every part
// against its registry. On failure returns false with a message naming the
// unknown part and listing the known names.
bool ParseMethod(const std::string& text, MethodSpec* spec, std::string* error);
std::unique_ptr<Controller> CreateController(const MethodSpec& spec,
                                             std::string* error);
std::vector<std::string> PresetNames();

}  // namespace riskmpc

#endif  // RISKMPC_SOLVERS_METHODS_H_
