// What the learned models of a closed loop believe (docs/learning.md,
// "Inspecting the learned models"): drives one seed of a scenario with one
// learned method, as the ablation runner does, and prints
// - the GP hyperparameters of the ego residual and of the first obstacle
//   (in standardised units) and their targets' scales, at every stage where
//   they change (the fit, each refit);
// - every `--every` stages, the predictive variance of the four residual
//   outputs at the ego's state and input, of the first obstacle's four
//   increments at its state, and the trace of that obstacle's forecast
//   position covariance at the horizon's end;
// - their means over stages --from to --to.
// It takes the ablation's flags (--scenario, --methods (the first is used),
// --first_seed, --steps and every study setting) and its own --every,
// --from and --to.
//
//   docs_inspect_learned_models --methods=dr-ut-mpc --first_seed=0
//       --fit_delay=5 --refit_every=50 --from=106 --to=149
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ablation_runner.h"
#include "riskmpc/core/closed_loop.h"
#include "riskmpc/core/scenario.h"
#include "riskmpc/solvers/methods.h"
#include "riskmpc/solvers/mpc_controller.h"

namespace {

std::string Describe(const riskmpc::GaussianProcess& gp) {
  std::string text;
  char buffer[64];
  for (const riskmpc::GpHyperparameters& h : gp.hyperparameters()) {
    std::snprintf(buffer, sizeof buffer, " [sf2 %.3g, sn2 %.3g, l",
                  h.signal_variance, h.noise_variance);
    text += buffer;
    for (int i = 0; i < h.lengthscales.size(); ++i) {
      std::snprintf(buffer, sizeof buffer, " %.3g", h.lengthscales[i]);
      text += buffer;
    }
    text += "]";
  }
  // The targets' scale the kernel sees them in (their standard deviation
  // at the last fit; slides keep it): a variance in standardised units
  // times its square is the variance in the targets' units.
  const riskmpc::Matrix raw = gp.Targets();
  const riskmpc::Matrix standardized = gp.StandardizedTargets();
  text += " scale";
  for (int c = 0; c < raw.cols(); ++c) {
    const double spread =
        standardized.col(c).maxCoeff() - standardized.col(c).minCoeff();
    const double scale =
        spread > 0.0 ? (raw.col(c).maxCoeff() - raw.col(c).minCoeff()) / spread
                     : 1.0;
    std::snprintf(buffer, sizeof buffer, " %.3g", scale);
    text += buffer;
  }
  return text;
}

// Reads an integer flag --name=V out of args (removing it); false on a
// malformed value.
bool TakeIntFlag(const std::string& name, std::vector<std::string>* args,
                 int* value) {
  const std::string prefix = "--" + name + "=";
  for (auto it = args->begin(); it != args->end(); ++it) {
    if (it->rfind(prefix, 0) != 0) continue;
    try {
      size_t used = 0;
      *value = std::stoi(it->substr(prefix.size()), &used);
      if (used != it->size() - prefix.size()) return false;
    } catch (const std::exception&) {
      return false;
    }
    args->erase(it);
    return true;
  }
  return true;
}

// Running sums of the printed quantities over [from, to].
struct Means {
  int stages = 0;
  double ego[4] = {0, 0, 0, 0};
  double obstacle[4] = {0, 0, 0, 0};
  int forecasts = 0;  // of them, the stages that forecast the obstacle
  double forecast_trace = 0.0;
};

// Wraps the method's controller: RunClosedLoop drives it exactly as the
// ablation runner does, and after each stage it reads the learned models.
class Inspector final : public riskmpc::Controller {
 public:
  Inspector(std::unique_ptr<riskmpc::Controller> controller, int every,
            int from, int to)
      : controller_(std::move(controller)),
        mpc_(dynamic_cast<riskmpc::MpcController*>(controller_.get())),
        every_(every),
        from_(from),
        to_(to) {}
  bool is_learned_mpc() const { return mpc_ != nullptr; }
  const Means& means() const { return means_; }

  std::string name() const override { return controller_->name(); }
  bool Reset(const riskmpc::Scenario& scenario, std::string* error) override {
    stage_ = 0;
    return controller_->Reset(scenario, error);
  }
  riskmpc::Input Compute(const std::vector<riskmpc::Observation>& history,
                         riskmpc::StageReport* report) override {
    const riskmpc::Input u = controller_->Compute(history, report);
    if (mpc_->learning_active() && mpc_->num_obstacle_models() > 0) {
      Inspect(history.back(), u, *report);
    }
    ++stage_;
    return u;
  }

 private:
  void Inspect(const riskmpc::Observation& obs, const riskmpc::Input& u,
               const riskmpc::StageReport& report) {
    const std::string fit = "ego" + Describe(mpc_->ego_model()->gp()) +
                            "\n  obstacle 0" +
                            Describe(mpc_->obstacle_model(0).gp());
    if (fit != last_fit_) {
      std::printf("stage %d: hyperparameters\n  %s\n", stage_, fit.c_str());
      last_fit_ = fit;
    }
    // The residual at this stage's state and input, the obstacle's next
    // increment at its state, and the forecast the plan was made with.
    double xu[6], mean[4], ego_var[4], obstacle_var[4];
    for (int i = 0; i < 4; ++i) xu[i] = obs.ego[i];
    xu[4] = u[0];
    xu[5] = u[1];
    if (!mpc_->ego_model()->Predict(xu, mean, ego_var, nullptr, nullptr) ||
        !mpc_->obstacle_model(0).Predict(obs.obstacles[0].data(), mean,
                                         obstacle_var, nullptr, nullptr)) {
      std::printf("stage %d: a prediction failed\n", stage_);
      return;
    }
    // A stage that fell back before forecasting has no forecast.
    const bool forecast = !report.predicted_obstacles.empty() &&
                          !report.predicted_obstacles[0].covariances.empty();
    const double trace =
        forecast ? report.predicted_obstacles[0].covariances.back().trace()
                 : 0.0;
    if (stage_ % every_ == 0) {
      char trace_text[32] = "none";
      if (forecast) {
        std::snprintf(trace_text, sizeof trace_text, "%.3g m^2", trace);
      }
      std::printf(
          "stage %d: ego residual variance %.3g %.3g %.3g %.3g | obstacle "
          "increment variance %.3g %.3g %.3g %.3g | forecast trace %s\n",
          stage_, ego_var[0], ego_var[1], ego_var[2], ego_var[3],
          obstacle_var[0], obstacle_var[1], obstacle_var[2], obstacle_var[3],
          trace_text);
    }
    if (stage_ >= from_ && (to_ < 0 || stage_ <= to_)) {
      ++means_.stages;
      for (int i = 0; i < 4; ++i) {
        means_.ego[i] += ego_var[i];
        means_.obstacle[i] += obstacle_var[i];
      }
      means_.forecasts += forecast ? 1 : 0;
      means_.forecast_trace += trace;
    }
  }

  std::unique_ptr<riskmpc::Controller> controller_;
  riskmpc::MpcController* mpc_;
  int every_, from_, to_;
  int stage_ = 0;
  std::string last_fit_;
  Means means_;
};

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  int every = 10, from = 0, to = -1;
  if (!TakeIntFlag("every", &args, &every) ||
      !TakeIntFlag("from", &args, &from) || !TakeIntFlag("to", &args, &to) ||
      every < 1) {
    std::cerr << "--every, --from and --to take integers (--every >= 1)\n";
    return 2;
  }
  riskmpc::AblationOptions options;
  std::string error;
  if (!riskmpc::ParseAblationFlags(args, &options, &error) ||
      !options.IsValid(&error)) {
    std::cerr << error << "\n";
    return 2;
  }
  std::optional<riskmpc::Scenario> scenario =
      riskmpc::LoadScenario(options.scenario, &error);
  riskmpc::MethodSpec spec;
  if (!scenario ||
      !riskmpc::ParseMethod(options.methods.front(), &spec, &error)) {
    std::cerr << error << "\n";
    return 2;
  }
  spec.settings = options.method_settings;
  Inspector inspector(riskmpc::CreateController(spec, &error), every, from, to);
  if (!inspector.is_learned_mpc() || !spec.learning) {
    std::cerr << options.methods.front() << ": not a learned MPC method "
              << error << "\n";
    return 2;
  }
  riskmpc::RunOptions run;
  run.seed = options.first_seed;
  run.steps = options.steps;
  run.stop_on_collision = options.stop_on_collision;
  riskmpc::RunMetrics metrics;
  if (!riskmpc::RunClosedLoop(*scenario, &inspector, run, &metrics, &error)) {
    std::cerr << error << "\n";
    return 1;
  }
  std::cout << metrics.Summary() << "\n";
  const Means& m = inspector.means();
  if (m.stages > 0) {
    const double n = m.stages;
    std::printf(
        "mean over %d learned stages from %d: ego residual variance %.3g %.3g "
        "%.3g %.3g | obstacle increment variance %.3g %.3g %.3g %.3g | "
        "forecast trace %.3g m^2 (over the %d stages with a forecast)\n",
        m.stages, from, m.ego[0] / n, m.ego[1] / n, m.ego[2] / n, m.ego[3] / n,
        m.obstacle[0] / n, m.obstacle[1] / n, m.obstacle[2] / n,
        m.obstacle[3] / n,
        m.forecasts > 0 ? m.forecast_trace / m.forecasts : 0.0, m.forecasts);
  }
  return 0;
}
