// The risk-measure plugin family: from a weighted safety-loss sample set to
// one number rho(L) and its gradient with respect to the sample values. The
// MPC constrains rho(L_k) <= 0 at every stage (paper eq. 11c).
//
// Convention for epsilon: the paper's confidence level. CVaR_eps averages the
// worst (1 - eps) share of the loss distribution; eps = 0.95 looks at the
// worst 5 %.
//
// Every measure is translation equivariant, rho(L + c) = rho(L) + c; whether
// it is also monotone or positively homogeneous is reported by properties()
// (the conformance suite in tests/risk checks all three).
//
//   riskmpc::RiskOptions options;           // eps = 0.95, theta = 0.1
//   std::string error;
//   auto rho = riskmpc::CreateRiskMeasure("dr_cvar_bound", options, &error);
//   Eigen::VectorXd grad;
//   double value = rho->Evaluate(samples, &grad);
//
// A new measure is a class derived from RiskMeasure plus one call to
// RegisterRiskMeasure, or a templated functor wrapped by
// AutoDiffRiskMeasure (riskmpc/risk/autodiff_risk_measure.h).
#ifndef RISKMPC_RISK_RISK_MEASURE_H_
#define RISKMPC_RISK_RISK_MEASURE_H_

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "riskmpc/propagation/loss_samples.h"

namespace riskmpc {

struct RiskOptions {
  double epsilon = 0.95;  // confidence level, in (0, 1)
  double theta = 0.1;     // Wasserstein radius, >= 0
  // Width s (loss units) of the smooth standard deviation used by the
  // mean-sigma measures: sigma = sqrt((v + sqrt(v^2 + s^4)) / 2) for the
  // variance v. Differentiable at v = 0 (stage 0) and for v < 0 (UT
  // cancellation); 0 < sigma - sqrt(max(v, 0)) <= s / sqrt(2). > 0.
  double sigma_smoothing = 1e-3;
  // Width h (loss units) of the quadratic smoothing of (x)^+ in the
  // Rockafellar-Uryasev form of the empirical CVaR: 0 <= smoothed - exact
  // <= h / (8 (1 - eps)). > 0.
  double cvar_smoothing = 1e-3;
  // Returns false with a message naming the field and value when invalid.
  bool IsValid(std::string* error) const;
};

// Structural properties a measure guarantees; the conformance suite tests
// each one that is claimed.
struct RiskMeasureProperties {
  // L <= L' elementwise implies rho(L) <= rho(L'), for sample sets with
  // non-negative mean weights.
  bool monotone = false;
  // rho(a L) = a rho(L) for a > 0 with the RiskOptions the measure was
  // created with, up to the documented smoothing errors. The theta terms do
  // not scale with the loss, so measures that add one claim it only at
  // theta = 0.
  bool positively_homogeneous = false;
};

class RiskMeasure {
 public:
  virtual ~RiskMeasure() = default;
  virtual std::string name() const = 0;
  // rho(L). When gradient is not null it is resized to samples.size() and
  // receives d rho / d L_i. Samples whose weight vectors disagree in size
  // with the values are a contract violation (the process aborts).
  virtual double Evaluate(const LossSamples& samples,
                          Eigen::VectorXd* gradient) const = 0;
  virtual RiskMeasureProperties properties() const { return {}; }
};

using RiskMeasureFactory =
    std::function<std::unique_ptr<RiskMeasure>(const RiskOptions&)>;

// Registry by name ("mean", "expected", "var_gaussian", "cvar_gaussian",
// "cvar_moment", "dr_cvar_bound", "cvar_empirical", "dr_cvar_wasserstein1",
// "dr_cvar_wasserstein2", and any registered by the user). Built-ins are
// registered on first use. Create returns null with *error set for an
// unknown name or invalid options.
std::unique_ptr<RiskMeasure> CreateRiskMeasure(const std::string& name,
                                               const RiskOptions& options,
                                               std::string* error);
// Returns false when the name is taken.
bool RegisterRiskMeasure(const std::string& name, RiskMeasureFactory factory);
std::vector<std::string> RiskMeasureNames();

// Registers a RiskMeasure subclass constructible from const RiskOptions&:
//   RegisterRiskMeasureClass<MyMeasure>("my_measure");
template <typename Measure>
bool RegisterRiskMeasureClass(const std::string& name) {
  return RegisterRiskMeasure(name, [](const RiskOptions& options) {
    return std::unique_ptr<RiskMeasure>(new Measure(options));
  });
}

// Contract check for implementations: aborts with a message naming the
// measure when the weights or the centre index do not fit the values.
void CheckLossSamplesOrDie(const LossSamples& samples, const char* measure);

}  // namespace riskmpc

#endif  // RISKMPC_RISK_RISK_MEASURE_H_
