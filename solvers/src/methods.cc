#include "riskmpc/solvers/methods.h"

#include "riskmpc/core/path_follower.h"

namespace riskmpc {

std::vector<std::string> PresetNames() { return {"path-follower"}; }

bool ParseMethod(const std::string& text, MethodSpec* spec, std::string* error) {
  if (text == "path-follower") {
    *spec = MethodSpec();
    spec->name = text;
    spec->learning = false;
    return true;
  }
  if (error) *error = "unknown method '" + text + "'; known presets: path-follower";
  return false;
}

std::unique_ptr<Controller> CreateController(const MethodSpec& spec,
                                             std::string* error) {
  if (spec.name == "path-follower") return std::make_unique<PathFollower>();
  if (error) *error = "no controller for method '" + spec.name + "'";
  return nullptr;
}

}  // namespace riskmpc
