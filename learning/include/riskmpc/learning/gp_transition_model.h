// The learned obstacle motion xi(t+1) = f_env(xi(t)) of paper Sec. III-A as
// a StochasticModel over the obstacle state [x, y, phi, v]: the mean and
// variance of the NEXT state, with Jacobians w.r.t. the current state.
//
// Internally the GP learns one-step increments by default (as the paper's
// code does), so mean = xi + mu_inc(features(xi)) and the Jacobian is
// I + d mu_inc / d xi; with learn_increments = false it learns the next state
// directly. Components left out of learned_outputs are predicted as
// persisting (next = current) with zero variance.
//
//   riskmpc::GpTransitionModel env;       // paper features [x, y, v]
//   riskmpc::GpDataset data;              // BuildObstacleDataset(kIncrement)
//   env.Fit(data, /*learn_hyperparameters=*/true, nullptr);
//   double xi[4] = {10, 2, 0.1, 4}, next[4], var[4], dnext[16];
//   env.Predict(xi, next, var, dnext, nullptr);
#ifndef RISKMPC_LEARNING_GP_TRANSITION_MODEL_H_
#define RISKMPC_LEARNING_GP_TRANSITION_MODEL_H_

#include <memory>
#include <string>
#include <vector>

#include "riskmpc/core/stochastic_model.h"
#include "riskmpc/learning/gaussian_process.h"
#include "riskmpc/learning/gp_dataset.h"
#include "riskmpc/learning/hyperparameter_fit.h"

namespace riskmpc {
namespace internal {
class FeaturedGp;
}

class GpTransitionModel final : public StochasticModel {
 public:
  struct Options {
    // A FeatureMapNames() entry taking the 4 obstacle states. Default
    // "obstacle_xyv", the paper's code; "obstacle_heading_trig"
    // ([cos phi, sin phi, v]) does not depend on where the obstacle is.
    std::string feature_map = "obstacle_xyv";
    // Targets are increments (dataset ObstacleTarget::kIncrement) when true,
    // next states (kNextState) when false.
    bool learn_increments = true;
    // Which of [x, y, phi, v] the GP learns (each once, ascending).
    std::vector<int> learned_outputs = {0, 1, 2, 3};
    // Defaults as GaussianProcess::Options except window_size = 50 and
    // share_hyperparameters = false (one GP per output, the paper's code).
    GaussianProcess::Options gp = DefaultGpOptions();
    GpHyperparameters initial;  // empty lengthscales: all 1 (ARD)
    HyperparameterFitOptions hyperparameter_fit;
    bool IsValid(std::string* error) const;
    static GaussianProcess::Options DefaultGpOptions();
  };

  GpTransitionModel() : GpTransitionModel(Options()) {}
  explicit GpTransitionModel(const Options& options);
  ~GpTransitionModel() override;
  GpTransitionModel(const GpTransitionModel&) = delete;
  GpTransitionModel& operator=(const GpTransitionModel&) = delete;
  // An independent copy, fitted as this one is (for a fit that runs on
  // another thread while this model goes on predicting).
  std::unique_ptr<GpTransitionModel> Clone() const;

  // data.inputs M x 4 (states), data.targets M x 4 (increments or next
  // states, per learn_increments; only learned_outputs columns are used).
  bool Fit(const GpDataset& data, bool learn_hyperparameters,
           GpFitReport* report);
  // One new transition: state (4) and its target (4, as in Fit).
  bool Push(const double* state, const double* target, GpFitReport* report);

  int NumInputs() const override { return 4; }
  int NumOutputs() const override { return 4; }
  bool Predict(const double* state, double* mean, double* variance,
               double* mean_jacobian, double* variance_jacobian) const override;

  bool fitted() const;
  const GaussianProcess& gp() const;
  const Options& options() const { return options_; }
  const std::string& options_error() const { return options_error_; }

 private:
  Options options_;
  std::string options_error_;
  std::unique_ptr<internal::FeaturedGp> model_;
};

}  // namespace riskmpc

#endif  // RISKMPC_LEARNING_GP_TRANSITION_MODEL_H_
