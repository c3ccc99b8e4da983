#include "featured_gp.h"

#include <cmath>

#include "rbf_internal.h"

namespace riskmpc {
namespace internal {

bool FeaturedGp::CheckOptions(
    const std::string& model, const GaussianProcess::Options& gp,
    const HyperparameterFitOptions& fit_options,
    const std::function<bool(std::string*)>& model_checks,
    const std::string& feature_map, int input_dim, std::string* error) {
  std::string e;
  if (!gp.IsValid(&e) || !fit_options.IsValid(&e)) {
    if (error) *error = model + "::Options: " + e;
    return false;
  }
  if (model_checks && !model_checks(error)) return false;
  FeaturedGp probe;
  if (!probe.Init(feature_map, input_dim, gp, &e)) {
    if (error) *error = model + "::Options.feature_map: " + e;
    return false;
  }
  return true;
}

bool FeaturedGp::Init(const std::string& feature_map, int input_dim,
                      const GaussianProcess::Options& gp_options,
                      std::string* error) {
  FeatureMap::Options fo;
  fo.input_dim = input_dim;
  features_ = CreateFeatureMap(feature_map, fo, error);
  if (features_ == nullptr) return false;
  if (features_->NumInputs() != input_dim) {
    if (error) {
      *error = "feature map '" + feature_map + "' takes " +
               std::to_string(features_->NumInputs()) + " inputs, the model " +
               std::to_string(input_dim);
    }
    features_.reset();
    return false;
  }
  if (features_->NumOutputs() > kMaxFeatures) {
    if (error) {
      *error = "feature map '" + feature_map + "' has " +
               std::to_string(features_->NumOutputs()) + " features (max " +
               std::to_string(kMaxFeatures) + ")";
    }
    features_.reset();
    return false;
  }
  if (!gp_options.IsValid(error)) {
    features_.reset();
    return false;
  }
  gp_ = GaussianProcess(gp_options);
  input_dim_ = input_dim;
  return true;
}

bool FeaturedGp::Fit(const GpDataset& data, const std::vector<int>& outputs,
                     const GpHyperparameters& initial, bool learn,
                     const HyperparameterFitOptions& fit_options,
                     const std::string& options_error,
                     const std::string& data_name, GpFitReport* report) {
  GpFitReport local;
  if (report == nullptr) report = &local;
  if (!options_error.empty()) {
    *report = GpFitReport();
    report->message = options_error;
    return false;
  }
  if (data.inputs.cols() != input_dim_ || data.targets.cols() != kDataTargets) {
    *report = GpFitReport();
    report->message = data_name + " data must be M x " +
                      std::to_string(input_dim_) + " inputs and M x " +
                      std::to_string(kDataTargets) + " targets, got " +
                      std::to_string(data.inputs.cols()) + " and " +
                      std::to_string(data.targets.cols()) + " columns";
    return false;
  }
  if (outputs.empty()) {
    return FitSelected(data.inputs, data.targets, initial, learn, fit_options,
                       report);
  }
  const int p = static_cast<int>(outputs.size());
  Matrix targets(data.targets.rows(), p);
  for (int a = 0; a < p; ++a) targets.col(a) = data.targets.col(outputs[a]);
  return FitSelected(data.inputs, targets, initial, learn, fit_options, report);
}

bool FeaturedGp::FitSelected(const Matrix& inputs, const Matrix& targets,
                             const GpHyperparameters& initial, bool learn,
                             const HyperparameterFitOptions& fit_options,
                             GpFitReport* report) {
  GpFitReport local;
  if (report == nullptr) report = &local;
  *report = GpFitReport();
  if (features_ == nullptr) {
    report->message = "model options were invalid; nothing to fit";
    return false;
  }
  if (inputs.cols() != input_dim_ || targets.cols() > kMaxOutputs) {
    report->message = "inputs must have " + std::to_string(input_dim_) +
                      " columns, got " + std::to_string(inputs.cols());
    return false;
  }
  if (inputs.rows() != targets.rows()) {
    report->message =
        "mismatched dimensions: " + std::to_string(inputs.rows()) +
        " inputs but " + std::to_string(targets.rows()) + " targets";
    return false;
  }
  // A dataset longer than the window: keep its most recent part.
  const int window = gp_.options().window_size;
  const int first =
      window > 0 && inputs.rows() > window ? inputs.rows() - window : 0;
  const int m = static_cast<int>(inputs.rows()) - first;
  const int df = features_->NumOutputs();
  Matrix f(m, df);
  for (int i = 0; i < m; ++i) {
    double xi[kMaxFeatures * 4], fi[kMaxFeatures];
    for (int j = 0; j < input_dim_; ++j) xi[j] = inputs(first + i, j);
    features_->Evaluate(xi, fi, nullptr);
    for (int j = 0; j < df; ++j) f(i, j) = fi[j];
  }
  std::vector<GpHyperparameters> hyper;
  if (gp_.fitted() && gp_.NumOutputs() == targets.cols()) {
    hyper = gp_.hyperparameters();
    if (gp_.options().share_hyperparameters) hyper.resize(1);
  } else {
    GpHyperparameters h = initial;
    if (h.lengthscales.size() == 0) h.lengthscales = Vector::Ones(df);
    const int sets = gp_.options().share_hyperparameters
                         ? 1
                         : static_cast<int>(targets.cols());
    hyper.assign(sets, h);
  }
  if (!gp_.Fit(f, targets.bottomRows(m), hyper, report)) return false;
  if (first > 0) {
    report->warnings.push_back("kept the last " + std::to_string(m) + " of " +
                               std::to_string(inputs.rows()) +
                               " samples (Options.gp.window_size)");
  }
  auto join = [report] {
    report->message.clear();
    for (const auto& w : report->warnings) {
      report->message += (report->message.empty() ? "" : "; ") + w;
    }
  };
  if (!learn) {
    join();
    return true;
  }
  HyperparameterFitReport fit;
  if (!LearnHyperparameters(fit_options, &gp_, &fit)) {
    report->warnings.push_back("hyperparameter fit failed (" + fit.message +
                               "); kept the previous hyperparameters");
  }
  const std::vector<std::string> warnings = report->warnings;
  if (!gp_.Refit(gp_.options().share_hyperparameters
                     ? std::vector<GpHyperparameters>{gp_.hyperparameters()[0]}
                     : gp_.hyperparameters(),
                 report)) {
    return false;
  }
  report->warnings.insert(report->warnings.begin(), warnings.begin(),
                          warnings.end());
  join();
  return true;
}

bool FeaturedGp::Push(const double* input, const double* target,
                      const std::vector<int>& outputs, GpFitReport* report) {
  if (features_ == nullptr || !gp_.fitted()) {
    if (report) report->message = "Push called before a successful Fit";
    return false;
  }
  double f[kMaxFeatures], t[kDataTargets];
  features_->Evaluate(input, f, nullptr);
  if (outputs.empty()) return gp_.Slide(f, target, report);
  for (size_t a = 0; a < outputs.size(); ++a) t[a] = target[outputs[a]];
  return gp_.Slide(f, t, report);
}

bool FeaturedGp::Predict(const double* x, double* mean, double* variance,
                         double* mean_jacobian,
                         double* variance_jacobian) const {
  if (features_ == nullptr || !gp_.fitted()) return false;
  const int df = features_->NumOutputs(), p = gp_.NumOutputs();
  const bool jac = mean_jacobian != nullptr || variance_jacobian != nullptr;
  double f[kMaxFeatures], fj[kMaxFeatures * 4 * kMaxFeatures];
  double dm[kMaxOutputs * kMaxFeatures], dv[kMaxOutputs * kMaxFeatures];
  if (input_dim_ > 4 * kMaxFeatures) return false;
  if (!features_->Evaluate(x, f, jac ? fj : nullptr)) return false;
  if (!gp_.Predict(f, mean, variance, mean_jacobian ? dm : nullptr,
                   variance_jacobian ? dv : nullptr)) {
    return false;
  }
  // d(out)/dx = d(out)/df * df/dx, all row-major: four columns of an
  // output's row at a time (one entry alone, every step was a dependent
  // addition). Each entry's operations are those GCC made of the loop over
  // k that gave the published closed loops (two products per step): from
  // 0, every product rounded and added in turn, except the last one's,
  // fused, when df is odd.
  auto chain = [&](const double* dout_df, double* dout_dx) {
    const int pairs = df & ~1;
    for (int o = 0; o < p; ++o) {
      const double* a = dout_df + o * df;
      double* out = dout_dx + o * input_dim_;
      int c = 0;
      for (; c + 4 <= input_dim_; c += 4) {
        internal::Double4 s = {0.0, 0.0, 0.0, 0.0};
        for (int k = 0; k < pairs; ++k) {
          const internal::Double4 ak = {a[k], a[k], a[k], a[k]};
          const internal::Double4 fk =
              *internal::FourAt(fj + k * input_dim_ + c);
          internal::AddRoundedProduct(ak, fk, &s);
        }
        if (pairs < df) {
          const double al = a[pairs];
          const internal::Double4 ak = {al, al, al, al};
          const internal::Double4 fk =
              *internal::FourAt(fj + pairs * input_dim_ + c);
          internal::AddFusedProduct(ak, fk, &s);
        }
        *internal::FourAt(out + c) = s;
      }
      for (; c < input_dim_; ++c) {
        double s = 0.0;
        for (int k = 0; k < pairs; ++k) {
          internal::AddRoundedProduct(a[k], fj[k * input_dim_ + c], &s);
        }
        if (pairs < df) {
          s = internal::FusedMultiplyAdd(a[pairs], fj[pairs * input_dim_ + c],
                                         s);
        }
        out[c] = s;
      }
    }
  };
  if (mean_jacobian != nullptr) chain(dm, mean_jacobian);
  if (variance_jacobian != nullptr) chain(dv, variance_jacobian);
  return true;
}

}  // namespace internal
}  // namespace riskmpc
