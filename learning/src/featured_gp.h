// A GaussianProcess behind a FeatureMap: fits on features of raw inputs and
// predicts with Jacobians w.r.t. the raw inputs by the chain rule. Shared by
// GpResidualModel and GpTransitionModel. Internal to learning/.
#ifndef RISKMPC_LEARNING_SRC_FEATURED_GP_H_
#define RISKMPC_LEARNING_SRC_FEATURED_GP_H_

#include <memory>
#include <string>

#include "riskmpc/learning/feature_map.h"
#include "riskmpc/learning/gaussian_process.h"
#include "riskmpc/learning/hyperparameter_fit.h"

namespace riskmpc {
namespace internal {

class FeaturedGp {
 public:
  static constexpr int kMaxFeatures = 16;
  static constexpr int kMaxOutputs = 8;

  bool Init(const std::string& feature_map, int input_dim,
            const GaussianProcess::Options& gp_options, std::string* error);
  // inputs M x input_dim (raw), targets M x p. Hyperparameters: learned when
  // `learn` (starting from the current ones, or from `initial` before the
  // first fit), otherwise the current ones (or `initial`).
  bool Fit(const Matrix& inputs, const Matrix& targets,
           const GpHyperparameters& initial, bool learn,
           const HyperparameterFitOptions& fit_options, GpFitReport* report);
  bool Push(const double* input, const double* target, GpFitReport* report);
  bool Predict(const double* x, double* mean, double* variance,
               double* mean_jacobian, double* variance_jacobian) const;
  const GaussianProcess& gp() const { return gp_; }
  const FeatureMap& features() const { return *features_; }

 private:
  std::unique_ptr<FeatureMap> features_;
  GaussianProcess gp_;
  int input_dim_ = 0;
};

}  // namespace internal
}  // namespace riskmpc

#endif  // RISKMPC_LEARNING_SRC_FEATURED_GP_H_
