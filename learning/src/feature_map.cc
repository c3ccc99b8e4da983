#include "riskmpc/learning/feature_map.h"

#include <cmath>
#include <mutex>

#include "riskmpc/core/registry.h"

namespace riskmpc {

namespace {

using FeatureMapRegistry = Registry<FeatureMap, FeatureMap::Options>;

// Picks input components: f_i = x[indices[i]].
class SelectFeatureMap final : public FeatureMap {
 public:
  SelectFeatureMap(std::string name, int input_dim, std::vector<int> indices)
      : name_(std::move(name)),
        input_dim_(input_dim),
        indices_(std::move(indices)) {}
  int NumInputs() const override { return input_dim_; }
  int NumOutputs() const override { return static_cast<int>(indices_.size()); }
  std::string name() const override { return name_; }
  bool Evaluate(const double* x, double* f, double* jacobian) const override {
    const int m = NumOutputs();
    for (int i = 0; i < m; ++i) f[i] = x[indices_[i]];
    if (jacobian != nullptr) {
      for (int i = 0; i < m * input_dim_; ++i) jacobian[i] = 0.0;
      for (int i = 0; i < m; ++i) jacobian[i * input_dim_ + indices_[i]] = 1.0;
    }
    return true;
  }

 private:
  std::string name_;
  int input_dim_;
  std::vector<int> indices_;
};

// [cos h, sin h, x[rest]...]: heading without its 2 pi wrap.
class HeadingTrigFeatureMap final : public FeatureMap {
 public:
  HeadingTrigFeatureMap(std::string name, int input_dim, int heading,
                        std::vector<int> rest)
      : name_(std::move(name)),
        input_dim_(input_dim),
        heading_(heading),
        rest_(std::move(rest)) {}
  int NumInputs() const override { return input_dim_; }
  int NumOutputs() const override { return 2 + static_cast<int>(rest_.size()); }
  std::string name() const override { return name_; }
  bool Evaluate(const double* x, double* f, double* jacobian) const override {
    const double c = std::cos(x[heading_]), s = std::sin(x[heading_]);
    f[0] = c;
    f[1] = s;
    for (size_t i = 0; i < rest_.size(); ++i) f[2 + i] = x[rest_[i]];
    if (jacobian != nullptr) {
      const int m = NumOutputs();
      for (int i = 0; i < m * input_dim_; ++i) jacobian[i] = 0.0;
      jacobian[heading_] = -s;
      jacobian[input_dim_ + heading_] = c;
      for (size_t i = 0; i < rest_.size(); ++i) {
        jacobian[(2 + i) * input_dim_ + rest_[i]] = 1.0;
      }
    }
    return true;
  }

 private:
  std::string name_;
  int input_dim_;
  int heading_;
  std::vector<int> rest_;
};

void RegisterBuiltins() {
  static std::once_flag once;
  std::call_once(once, [] {
    FeatureMapRegistry::Register("identity", [](const FeatureMap::Options& o) {
      std::vector<int> all(o.input_dim);
      for (int i = 0; i < o.input_dim; ++i) all[i] = i;
      return std::make_unique<SelectFeatureMap>("identity", o.input_dim, all);
    });
    FeatureMapRegistry::Register(
        "select",
        [](const FeatureMap::Options& o) -> std::unique_ptr<FeatureMap> {
          if (o.indices.empty()) return nullptr;
          return std::make_unique<SelectFeatureMap>("select", o.input_dim,
                                                    o.indices);
        });
    FeatureMapRegistry::Register(
        "ego_position_free", [](const FeatureMap::Options&) {
          return std::make_unique<SelectFeatureMap>(
              "ego_position_free", 6, std::vector<int>{2, 3, 4, 5});
        });
    FeatureMapRegistry::Register(
        "ego_heading_trig", [](const FeatureMap::Options&) {
          return std::make_unique<HeadingTrigFeatureMap>(
              "ego_heading_trig", 6, 2, std::vector<int>{3, 4, 5});
        });
    FeatureMapRegistry::Register(
        "obstacle_xyv", [](const FeatureMap::Options&) {
          return std::make_unique<SelectFeatureMap>("obstacle_xyv", 4,
                                                    std::vector<int>{0, 1, 3});
        });
    FeatureMapRegistry::Register(
        "obstacle_heading_trig", [](const FeatureMap::Options&) {
          return std::make_unique<HeadingTrigFeatureMap>(
              "obstacle_heading_trig", 4, 2, std::vector<int>{3});
        });
  });
}

}  // namespace

bool FeatureMap::Options::IsValid(std::string* error) const {
  if (input_dim < 1) {
    if (error) {
      *error = "FeatureMap::Options.input_dim must be >= 1, got " +
               std::to_string(input_dim);
    }
    return false;
  }
  for (size_t i = 0; i < indices.size(); ++i) {
    if (indices[i] < 0 || indices[i] >= input_dim) {
      if (error) {
        *error = "FeatureMap::Options.indices[" + std::to_string(i) +
                 "] = " + std::to_string(indices[i]) + " is outside [0, " +
                 std::to_string(input_dim) + ")";
      }
      return false;
    }
  }
  return true;
}

std::unique_ptr<FeatureMap> CreateFeatureMap(const std::string& name,
                                             const FeatureMap::Options& options,
                                             std::string* error) {
  RegisterBuiltins();
  if (!options.IsValid(error)) return nullptr;
  std::string e;
  auto map = FeatureMapRegistry::Create(name, options, &e);
  if (map == nullptr && error != nullptr) {
    *error = e.empty() ? "feature map '" + name +
                             "' rejected its options (\"select\" needs "
                             "FeatureMap::Options.indices)"
                       : "feature map: " + e;
  }
  return map;
}

bool RegisterFeatureMap(
    const std::string& name,
    std::function<std::unique_ptr<FeatureMap>(const FeatureMap::Options&)>
        factory) {
  RegisterBuiltins();
  return FeatureMapRegistry::Register(name, std::move(factory));
}

std::vector<std::string> FeatureMapNames() {
  RegisterBuiltins();
  return FeatureMapRegistry::Names();
}

}  // namespace riskmpc
