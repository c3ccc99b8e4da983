// A registry from a string name to a factory, one per plugin family, so that
// command lines and scenario files name plugins and `--list` prints them.
//
//   using RiskRegistry = riskmpc::Registry<RiskMeasure, RiskMeasure::Options>;
//   RiskRegistry::Register("mean", [](const auto& o) {
//     return std::make_unique<MeanRisk>(o); });
//   std::unique_ptr<RiskMeasure> m = RiskRegistry::Create("mean", options,
//   &err);
#ifndef RISKMPC_CORE_REGISTRY_H_
#define RISKMPC_CORE_REGISTRY_H_

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace riskmpc {

template <typename Base, typename... Args>
class Registry {
 public:
  using Factory = std::function<std::unique_ptr<Base>(const Args&...)>;

  // Returns false when the name is taken.
  static bool Register(const std::string& name, Factory factory) {
    std::lock_guard<std::mutex> lock(Mutex());
    return Map().emplace(name, std::move(factory)).second;
  }

  // Returns null and fills *error (naming the unknown name and listing the
  // known ones) when the name is not registered.
  static std::unique_ptr<Base> Create(const std::string& name,
                                      const Args&... args, std::string* error) {
    Factory factory;
    {
      std::lock_guard<std::mutex> lock(Mutex());
      auto it = Map().find(name);
      if (it == Map().end()) {
        if (error != nullptr) {
          *error = "unknown name '" + name + "'; known: " + JoinedNames();
        }
        return nullptr;
      }
      factory = it->second;
    }
    return factory(args...);
  }

  static bool Contains(const std::string& name) {
    std::lock_guard<std::mutex> lock(Mutex());
    return Map().count(name) > 0;
  }

  // Sorted names.
  static std::vector<std::string> Names() {
    std::lock_guard<std::mutex> lock(Mutex());
    std::vector<std::string> names;
    for (const auto& kv : Map()) names.push_back(kv.first);
    return names;
  }

 private:
  static std::string JoinedNames() {
    std::string s;
    for (const auto& kv : Map()) s += (s.empty() ? "" : ", ") + kv.first;
    return s;
  }
  static std::map<std::string, Factory>& Map() {
    static std::map<std::string, Factory> map;
    return map;
  }
  static std::mutex& Mutex() {
    static std::mutex mutex;
    return mutex;
  }
};

}  // namespace riskmpc

#endif  // RISKMPC_CORE_REGISTRY_H_
