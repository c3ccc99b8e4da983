// Feature maps: what a learned model's GP actually sees, as a differentiable
// map from the model input (e.g. the stacked ego state and input
// [x, y, phi, v, a, delta]) to features, so that model Jacobians follow by the
// chain rule. Built-in names (FeatureMapNames()):
//   "identity"              all inputs (the paper's ego features)
//   "select"                the inputs listed in Options.indices
//   "ego_position_free"     [phi, v, a, delta]
//   "ego_heading_trig"      [cos phi, sin phi, v, a, delta]
//   "obstacle_xyv"          [x, y, v] of [x, y, phi, v] (the paper's code)
//   "obstacle_heading_trig" [cos phi, sin phi, v]
//
//   std::string error;
//   auto features = riskmpc::CreateFeatureMap(
//       "ego_heading_trig", riskmpc::FeatureMap::Options(), &error);
//   double xu[6] = {0, 0, 0.3, 5, 0, 0.1}, f[5], df[5 * 6];
//   features->Evaluate(xu, f, df);
#ifndef RISKMPC_LEARNING_FEATURE_MAP_H_
#define RISKMPC_LEARNING_FEATURE_MAP_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "riskmpc/core/differentiable_model.h"

namespace riskmpc {

class FeatureMap : public DifferentiableModel {
 public:
  struct Options {
    int input_dim = 6;         // used by "identity" and "select"
    std::vector<int> indices;  // used by "select"
    bool IsValid(std::string* error) const;
  };
  virtual std::string name() const = 0;
};

std::unique_ptr<FeatureMap> CreateFeatureMap(const std::string& name,
                                             const FeatureMap::Options& options,
                                             std::string* error);
bool RegisterFeatureMap(
    const std::string& name,
    std::function<std::unique_ptr<FeatureMap>(const FeatureMap::Options&)>
        factory);
std::vector<std::string> FeatureMapNames();

}  // namespace riskmpc

#endif  // RISKMPC_LEARNING_FEATURE_MAP_H_
