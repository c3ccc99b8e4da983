// The risk-measure plugin family: from a weighted safety-loss sample set to
// one number rho(L) and its gradient with respect to the sample values. The
// MPC constrains rho(L_k) <= 0 at every stage (paper eq. 11c).
//
// Convention for epsilon: the paper's confidence level. CVaR_eps averages the
// worst (1 - eps) share of the loss distribution; eps = 0.95 looks at the
// worst 5 %.
//
//   riskmpc::RiskOptions options;           // eps = 0.95, theta = 0.1
//   std::string error;
//   auto rho = riskmpc::CreateRiskMeasure("dr_cvar_bound", options, &error);
//   Eigen::VectorXd grad;
//   double value = rho->Evaluate(samples, &grad);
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
  bool IsValid(std::string* error) const;
};

class RiskMeasure {
 public:
  virtual ~RiskMeasure() = default;
  virtual std::string name() const = 0;
  // rho(L). When gradient is not null it is resized to samples.size() and
  // receives d rho / d L_i.
  virtual double Evaluate(const LossSamples& samples,
                          Eigen::VectorXd* gradient) const = 0;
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
bool RegisterRiskMeasure(const std::string& name, RiskMeasureFactory factory);
std::vector<std::string> RiskMeasureNames();

}  // namespace riskmpc

#endif  // RISKMPC_RISK_RISK_MEASURE_H_
