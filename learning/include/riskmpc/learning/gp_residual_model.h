// The learned ego mismatch g(x, u) = x(t+1) - f(x(t), u(t)) of paper
// Sec. III-A as a StochasticModel over [x, y, phi, v, a, delta]: four
// independent GP outputs (mean and variance of each residual component),
// through a configurable feature map, with Jacobians w.r.t. all six inputs
// by the chain rule. Propagators (propagation/) consume it.
//
//   riskmpc::GpResidualModel g;  // paper features, one GP per output
//   riskmpc::GpDataset data;     // from BuildResidualDataset
//   riskmpc::GpFitReport report;
//   g.Fit(data, /*learn_hyperparameters=*/true, &report);
//   double xu[6] = {0, 0, 0, 5, 0.2, 0.01}, mean[4], var[4], dmean[24];
//   g.Predict(xu, mean, var, dmean, nullptr);
//   g.Push(xu_new, residual_new, &report);  // sliding window, O(M^2)
#ifndef RISKMPC_LEARNING_GP_RESIDUAL_MODEL_H_
#define RISKMPC_LEARNING_GP_RESIDUAL_MODEL_H_

#include <memory>
#include <string>

#include "riskmpc/core/stochastic_model.h"
#include "riskmpc/learning/gaussian_process.h"
#include "riskmpc/learning/gp_dataset.h"
#include "riskmpc/learning/hyperparameter_fit.h"

namespace riskmpc {
namespace internal {
class FeaturedGp;
}

class GpResidualModel final : public StochasticModel {
 public:
  struct Options {
    // A FeatureMapNames() entry taking the 6 inputs. Default "identity": the
    // paper's [x, y, phi, v, a, delta]; "ego_position_free" and
    // "ego_heading_trig" generalise across the map.
    std::string feature_map = "identity";
    // GP options. The default here differs from GaussianProcess::Options in
    // one field: share_hyperparameters = false (one GP, with its own
    // hyperparameters, per residual component, as in the paper's code), and
    // window_size = 50 (the paper's M).
    GaussianProcess::Options gp = DefaultGpOptions();
    // Start of the first hyperparameter search (and the hyperparameters
    // used if never learned). Empty lengthscales: all 1 (ARD).
    GpHyperparameters initial;
    HyperparameterFitOptions hyperparameter_fit;
    bool IsValid(std::string* error) const;
    static GaussianProcess::Options DefaultGpOptions();
  };

  GpResidualModel() : GpResidualModel(Options()) {}
  explicit GpResidualModel(const Options& options);
  ~GpResidualModel() override;
  GpResidualModel(const GpResidualModel&) = delete;
  GpResidualModel& operator=(const GpResidualModel&) = delete;
  // An independent copy, fitted as this one is (for a fit that runs on
  // another thread while this model goes on predicting).
  std::unique_ptr<GpResidualModel> Clone() const;

  // data.inputs M x 6 ([x, u]), data.targets M x 4 (residuals). With
  // learn_hyperparameters, maximises the likelihood first (the closed loop
  // decides when); otherwise keeps the current hyperparameters.
  bool Fit(const GpDataset& data, bool learn_hyperparameters,
           GpFitReport* report);
  // One new transition: xu (6) and its residual (4).
  bool Push(const double* xu, const double* residual, GpFitReport* report);

  int NumInputs() const override { return 6; }
  int NumOutputs() const override { return 4; }
  bool Predict(const double* xu, double* mean, double* variance,
               double* mean_jacobian, double* variance_jacobian) const override;

  bool fitted() const;
  const GaussianProcess& gp() const;
  const Options& options() const { return options_; }
  // Empty when the options were valid.
  const std::string& options_error() const { return options_error_; }

 private:
  Options options_;
  std::string options_error_;
  std::unique_ptr<internal::FeaturedGp> model_;
};

}  // namespace riskmpc

#endif  // RISKMPC_LEARNING_GP_RESIDUAL_MODEL_H_
