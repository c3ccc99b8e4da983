// A risk measure from a templated functor of the sample values, with the
// gradient by forward-mode automatic differentiation (ceres::Jet), so that a
// new measure needs no hand-written derivative.
//
// The functor reads sizes, weights and the centre index from the sample set
// (as doubles) and the values through the templated pointer only:
//
//   struct MeanPlusTwoSigma {
//     explicit MeanPlusTwoSigma(const riskmpc::RiskOptions&) {}
//     template <typename T>
//     T operator()(const riskmpc::LossSamples& s, const T* values) const {
//       T mean(0.0), var(0.0);
//       for (int i = 0; i < s.size(); ++i) mean += s.mean_weights[i] *
//       values[i]; for (int i = 0; i < s.size(); ++i)
//         var += s.cov_weights[i] * (values[i] - mean) * (values[i] - mean);
//       using std::sqrt;
//       return mean + 2.0 * sqrt(var + 1e-6);
//     }
//   };
//   // One line registers it under a name (call it from a function run
//   // before the registry is used, e.g. main, or use the macro below in a
//   // translation unit of an executable):
//   riskmpc::RegisterAutoDiffRiskMeasure<MeanPlusTwoSigma>("mean_2sigma");
//
// Sample counts are only known at run time (9, 17, 200, 1000 ...), so the
// gradient is computed in passes over chunks of kStride values, each pass
// seeding the derivative parts of one chunk, as
// ceres::DynamicAutoDiffCostFunction does. A pass costs about kStride + 1
// evaluations of the functor in double, and ceil(n / kStride) passes are
// needed; a larger kStride trades fewer passes for wider Jets.
#ifndef RISKMPC_RISK_AUTODIFF_RISK_MEASURE_H_
#define RISKMPC_RISK_AUTODIFF_RISK_MEASURE_H_

#include <algorithm>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "ceres/jet.h"
#include "riskmpc/risk/risk_measure.h"

namespace riskmpc {

template <typename Functor, int kStride = 8>
class AutoDiffRiskMeasure final : public RiskMeasure {
 public:
  static_assert(kStride > 0, "kStride must be positive");

  // properties: what the functor guarantees; the conformance suite tests it.
  AutoDiffRiskMeasure(std::string name, Functor functor,
                      RiskMeasureProperties properties = {})
      : name_(std::move(name)),
        functor_(std::move(functor)),
        properties_(properties) {}

  std::string name() const override { return name_; }
  RiskMeasureProperties properties() const override { return properties_; }

  double Evaluate(const LossSamples& samples,
                  Eigen::VectorXd* gradient) const override {
    CheckLossSamplesOrDie(samples, name_.c_str());
    if (gradient == nullptr) return functor_(samples, samples.values.data());

    using JetT = ceres::Jet<double, kStride>;
    const int n = samples.size();
    // Per-thread scratch: no allocation once the largest size has been seen,
    // and two controllers on two threads do not share it.
    thread_local std::vector<JetT> jets;
    jets.resize(n);
    for (int i = 0; i < n; ++i) jets[i] = JetT(samples.values[i]);
    if (gradient->size() != n) gradient->resize(n);
    double value = 0.0;
    for (int start = 0; start < n; start += kStride) {
      const int end = std::min(n, start + kStride);
      for (int i = start; i < end; ++i) jets[i].v[i - start] = 1.0;
      const JetT result = functor_(samples, jets.data());
      for (int i = start; i < end; ++i) {
        (*gradient)[i] = result.v[i - start];
        jets[i].v[i - start] = 0.0;
      }
      value = result.a;
    }
    return value;
  }

 private:
  std::string name_;
  Functor functor_;
  RiskMeasureProperties properties_;
};

// Registers `name` as AutoDiffRiskMeasure<Functor, kStride>, the functor
// constructed from the RiskOptions given to CreateRiskMeasure. Returns false
// when the name is taken.
template <typename Functor, int kStride = 8>
bool RegisterAutoDiffRiskMeasure(const std::string& name,
                                 RiskMeasureProperties properties = {}) {
  return RegisterRiskMeasure(name, [name, properties](const RiskOptions& o) {
    return std::unique_ptr<RiskMeasure>(
        new AutoDiffRiskMeasure<Functor, kStride>(name, Functor(o),
                                                  properties));
  });
}

}  // namespace riskmpc

// Registration at static-initialisation time, for translation units linked
// directly into an executable or test (a static library's unused object
// files are dropped by the linker, registrations and all). The optional
// trailing arguments initialise RiskMeasureProperties {monotone,
// positively_homogeneous}:
//   RISKMPC_REGISTER_AUTODIFF_RISK_MEASURE("mean_2sigma", MeanPlusTwoSigma);
//   RISKMPC_REGISTER_AUTODIFF_RISK_MEASURE("entropic", Entropic, true, false);
#define RISKMPC_REGISTER_AUTODIFF_RISK_MEASURE(name, Functor, ...) \
  RISKMPC_AUTODIFF_RISK_CONCAT_(name, Functor, __LINE__, __VA_ARGS__)
#define RISKMPC_AUTODIFF_RISK_CONCAT_(name, Functor, line, ...) \
  RISKMPC_AUTODIFF_RISK_REGISTER_(name, Functor, line, __VA_ARGS__)
#define RISKMPC_AUTODIFF_RISK_REGISTER_(name, Functor, line, ...) \
  static const bool riskmpc_autodiff_risk_registered_##line =     \
      ::riskmpc::RegisterAutoDiffRiskMeasure<Functor>(            \
          name, ::riskmpc::RiskMeasureProperties{__VA_ARGS__})

#endif  // RISKMPC_RISK_AUTODIFF_RISK_MEASURE_H_
