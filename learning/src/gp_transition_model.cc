#include "riskmpc/learning/gp_transition_model.h"

#include "featured_gp.h"

namespace riskmpc {

GaussianProcess::Options GpTransitionModel::Options::DefaultGpOptions() {
  GaussianProcess::Options o;
  o.share_hyperparameters = false;
  o.window_size = 50;
  return o;
}

bool GpTransitionModel::Options::IsValid(std::string* error) const {
  auto check_outputs = [this](std::string* message) {
    if (learned_outputs.empty()) {
      if (message) {
        *message = "GpTransitionModel::Options.learned_outputs is empty";
      }
      return false;
    }
    for (size_t i = 0; i < learned_outputs.size(); ++i) {
      const int o = learned_outputs[i];
      if (o < 0 || o >= 4 || (i > 0 && o <= learned_outputs[i - 1])) {
        if (message) {
          *message = "GpTransitionModel::Options.learned_outputs[" +
                     std::to_string(i) + "] = " + std::to_string(o) +
                     ": need ascending distinct indices in [0, 4)";
        }
        return false;
      }
    }
    return true;
  };
  return internal::FeaturedGp::CheckOptions("GpTransitionModel", gp,
                                            hyperparameter_fit, check_outputs,
                                            feature_map, 4, error);
}

GpTransitionModel::GpTransitionModel(const Options& options)
    : options_(options), model_(std::make_unique<internal::FeaturedGp>()) {
  if (options_.IsValid(&options_error_)) {
    model_->Init(options_.feature_map, 4, options_.gp, &options_error_);
  }
}

GpTransitionModel::~GpTransitionModel() = default;

std::unique_ptr<GpTransitionModel> GpTransitionModel::Clone() const {
  auto copy = std::make_unique<GpTransitionModel>(options_);
  copy->model_->CopyFitFrom(*model_);
  return copy;
}

bool GpTransitionModel::Fit(const GpDataset& data, bool learn_hyperparameters,
                            GpFitReport* report) {
  return model_->Fit(data, options_.learned_outputs, options_.initial,
                     learn_hyperparameters, options_.hyperparameter_fit,
                     options_error_, "obstacle", report);
}

bool GpTransitionModel::Push(const double* state, const double* target,
                             GpFitReport* report) {
  return model_->Push(state, target, options_.learned_outputs, report);
}

bool GpTransitionModel::Predict(const double* state, double* mean,
                                double* variance, double* mean_jacobian,
                                double* variance_jacobian) const {
  const int p = static_cast<int>(options_.learned_outputs.size());
  double m[4], v[4], dm[16], dv[16];
  if (!model_->Predict(state, mean ? m : nullptr, variance ? v : nullptr,
                       mean_jacobian ? dm : nullptr,
                       variance_jacobian ? dv : nullptr)) {
    return false;
  }
  const double base = options_.learn_increments ? 1.0 : 0.0;
  // Unlearned components persist: next = current, zero variance.
  for (int i = 0; i < 4; ++i) {
    if (mean) mean[i] = state[i];
    if (variance) variance[i] = 0.0;
    for (int c = 0; c < 4; ++c) {
      if (mean_jacobian) mean_jacobian[i * 4 + c] = i == c ? 1.0 : 0.0;
      if (variance_jacobian) variance_jacobian[i * 4 + c] = 0.0;
    }
  }
  for (int a = 0; a < p; ++a) {
    const int i = options_.learned_outputs[a];
    if (mean) mean[i] = base * state[i] + m[a];
    if (variance) variance[i] = v[a];
    for (int c = 0; c < 4; ++c) {
      if (mean_jacobian) {
        mean_jacobian[i * 4 + c] = (i == c ? base : 0.0) + dm[a * 4 + c];
      }
      if (variance_jacobian) variance_jacobian[i * 4 + c] = dv[a * 4 + c];
    }
  }
  return true;
}

bool GpTransitionModel::fitted() const { return model_->gp().fitted(); }
const GaussianProcess& GpTransitionModel::gp() const { return model_->gp(); }

}  // namespace riskmpc
