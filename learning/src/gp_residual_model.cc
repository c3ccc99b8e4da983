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
  std::string e;
  if (!gp.IsValid(&e) || !hyperparameter_fit.IsValid(&e)) {
    if (error) *error = "GpResidualModel::Options: " + e;
    return false;
  }
  internal::FeaturedGp probe;
  if (!probe.Init(feature_map, 6, gp, &e)) {
    if (error) *error = "GpResidualModel::Options.feature_map: " + e;
    return false;
  }
  return true;
}

GpResidualModel::GpResidualModel(const Options& options)
    : options_(options), model_(std::make_unique<internal::FeaturedGp>()) {
  if (options_.IsValid(&options_error_)) {
    model_->Init(options_.feature_map, 6, options_.gp, &options_error_);
  }
}

GpResidualModel::~GpResidualModel() = default;

bool GpResidualModel::Fit(const GpDataset& data, bool learn_hyperparameters,
                          GpFitReport* report) {
  GpFitReport local;
  if (report == nullptr) report = &local;
  if (!options_error_.empty()) {
    *report = GpFitReport();
    report->message = options_error_;
    return false;
  }
  if (data.inputs.cols() != 6 || data.targets.cols() != 4) {
    *report = GpFitReport();
    report->message =
        "residual data must be M x 6 inputs and M x 4 "
        "targets, got " +
        std::to_string(data.inputs.cols()) + " and " +
        std::to_string(data.targets.cols()) + " columns";
    return false;
  }
  return model_->Fit(data.inputs, data.targets, options_.initial,
                     learn_hyperparameters, options_.hyperparameter_fit,
                     report);
}

bool GpResidualModel::Push(const double* xu, const double* residual,
                           GpFitReport* report) {
  return model_->Push(xu, residual, report);
}

bool GpResidualModel::Predict(const double* xu, double* mean, double* variance,
                              double* mean_jacobian,
                              double* variance_jacobian) const {
  return model_->Predict(xu, mean, variance, mean_jacobian, variance_jacobian);
}

bool GpResidualModel::fitted() const { return model_->gp().fitted(); }
const GaussianProcess& GpResidualModel::gp() const { return model_->gp(); }

}  // namespace riskmpc
