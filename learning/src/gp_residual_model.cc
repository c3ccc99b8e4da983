#include "riskmpc/learning/gp_residual_model.h"

#include "featured_gp.h"

namespace riskmpc {

GaussianProcess::Options GpResidualModel::Options::DefaultGpOptions() {
  GaussianProcess::Options o;
  o.share_hyperparameters = false;
  o.window_size = 50;
  return o;
}

bool GpResidualModel::Options::IsValid(std::string* error) const {
  return internal::FeaturedGp::CheckOptions("GpResidualModel", gp,
                                            hyperparameter_fit, nullptr,
                                            feature_map, 6, error);
}

GpResidualModel::GpResidualModel(const Options& options)
    : options_(options), model_(std::make_unique<internal::FeaturedGp>()) {
  if (options_.IsValid(&options_error_)) {
    model_->Init(options_.feature_map, 6, options_.gp, &options_error_);
  }
}

GpResidualModel::~GpResidualModel() = default;

std::unique_ptr<GpResidualModel> GpResidualModel::Clone() const {
  auto copy = std::make_unique<GpResidualModel>(options_);
  copy->model_->CopyFitFrom(*model_);
  return copy;
}

bool GpResidualModel::Fit(const GpDataset& data, bool learn_hyperparameters,
                          GpFitReport* report) {
  return model_->Fit(data, /*outputs=*/{}, options_.initial,
                     learn_hyperparameters, options_.hyperparameter_fit,
                     options_error_, "residual", report);
}

bool GpResidualModel::Push(const double* xu, const double* residual,
                           GpFitReport* report) {
  return model_->Push(xu, residual, /*outputs=*/{}, report);
}

bool GpResidualModel::Predict(const double* xu, double* mean, double* variance,
                              double* mean_jacobian,
                              double* variance_jacobian) const {
  return model_->Predict(xu, mean, variance, mean_jacobian, variance_jacobian);
}

bool GpResidualModel::fitted() const { return model_->gp().fitted(); }
const GaussianProcess& GpResidualModel::gp() const { return model_->gp(); }

}  // namespace riskmpc
