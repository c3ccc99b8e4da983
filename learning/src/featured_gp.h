// A GaussianProcess behind a FeatureMap: fits on features of raw inputs and
// predicts with Jacobians w.r.t. the raw inputs by the chain rule. Shared by
// GpResidualModel and GpTransitionModel. Internal to learning/.
#ifndef RISKMPC_LEARNING_SRC_FEATURED_GP_H_
#define RISKMPC_LEARNING_SRC_FEATURED_GP_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "riskmpc/learning/feature_map.h"
#include "riskmpc/learning/gaussian_process.h"
#include "riskmpc/learning/gp_dataset.h"
#include "riskmpc/learning/hyperparameter_fit.h"

namespace riskmpc {
namespace internal {

class FeaturedGp {
 public:
  static constexpr int kMaxFeatures = 16;
  static constexpr int kMaxOutputs = 8;

  // Both models' data have this many target columns; a model learns some
  // or all of them.
  static constexpr int kDataTargets = 4;

  // The checks both models' Options::IsValid make, in this order: the GP
  // and fit options, then `model_checks` (may be empty; it writes its own
  // message), then that `feature_map` takes `input_dim` inputs. `model`
  // (e.g. "GpResidualModel") prefixes the messages.
  static bool CheckOptions(
      const std::string& model, const GaussianProcess::Options& gp,
      const HyperparameterFitOptions& fit_options,
      const std::function<bool(std::string*)>& model_checks,
      const std::string& feature_map, int input_dim, std::string* error);

  bool Init(const std::string& feature_map, int input_dim,
            const GaussianProcess::Options& gp_options, std::string* error);
  // A model's Fit. Fails with `options_error` when it is not empty (the
  // model's options were invalid), then unless data holds M x input_dim
  // (raw) inputs and M x kDataTargets targets; `data_name` names the data in
  // that message. Learns the target columns `outputs` (ascending; all when
  // empty). Hyperparameters: learned when `learn` (starting from the current
  // ones, or from `initial` before the first fit), otherwise the current ones
  // (or `initial`).
  bool Fit(const GpDataset& data, const std::vector<int>& outputs,
           const GpHyperparameters& initial, bool learn,
           const HyperparameterFitOptions& fit_options,
           const std::string& options_error, const std::string& data_name,
           GpFitReport* report);
  // One new sample: input (input_dim) and its kDataTargets targets, of which
  // the columns `outputs` are learned, as in Fit.
  bool Push(const double* input, const double* target,
            const std::vector<int>& outputs, GpFitReport* report);
  bool Predict(const double* x, double* mean, double* variance,
               double* mean_jacobian, double* variance_jacobian) const;
  const GaussianProcess& gp() const { return gp_; }
  const FeatureMap& features() const { return *features_; }
  // Takes other's fitted GP (data, hyperparameters, factors); the feature
  // maps hold no state, so this makes a model Init-ed alike its copy.
  void CopyFitFrom(const FeaturedGp& other) { gp_ = other.gp_; }

 private:
  bool FitSelected(const Matrix& inputs, const Matrix& targets,
                   const GpHyperparameters& initial, bool learn,
                   const HyperparameterFitOptions& fit_options,
                   GpFitReport* report);

  std::unique_ptr<FeatureMap> features_;
  GaussianProcess gp_;
  int input_dim_ = 0;
};

}  // namespace internal
}  // namespace riskmpc

#endif  // RISKMPC_LEARNING_SRC_FEATURED_GP_H_
