// Tutorial 2 (docs/tutorials/add_propagator.md): a propagator that wraps the
// built-in unscented one and inflates the obstacle forecast covariances by a
// factor, a cheap guard against an over-confident obstacle GP. Registered
// under "inflated_ut" and used once through the method string
// "inflated_ut/dr_cvar_bound/ceres_al".
//
//   docs_add_propagator [--steps=N]
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "riskmpc/core/closed_loop.h"
#include "riskmpc/core/scenario.h"
#include "riskmpc/propagation/propagator.h"
#include "riskmpc/solvers/methods.h"

namespace {

class InflatedUtPropagator final : public riskmpc::Propagator {
 public:
  InflatedUtPropagator(std::unique_ptr<riskmpc::Propagator> ut, double factor)
      : ut_(std::move(ut)), factor_(factor) {}

  std::string name() const override { return "inflated_ut"; }

  // The ego side is unchanged: the wrapped UT does it, with its Jacobians.
  bool Propagate(const riskmpc::PropagationProblem& problem,
                 const Eigen::MatrixX2d& controls, bool with_sensitivities,
                 riskmpc::Propagation* out, std::string* error) const override {
    return ut_->Propagate(problem, controls, with_sensitivities, out, error);
  }

  // Runs once per control step, outside the optimizer, so scaling here costs
  // nothing inside the solve.
  bool ForecastObstacle(const riskmpc::StochasticModel& transition,
                        const riskmpc::ObstacleState& xi0, int horizon,
                        riskmpc::ObstacleForecast* out,
                        std::string* error) const override {
    if (!ut_->ForecastObstacle(transition, xi0, horizon, out, error)) {
      return false;
    }
    for (riskmpc::StateMatrix& c : out->covariances) c *= factor_;
    return true;
  }

 private:
  std::unique_ptr<riskmpc::Propagator> ut_;
  double factor_;
};

// One line registers it; the factory receives the PropagatorOptions the
// controller was configured with and hands them on to the wrapped UT.
bool RegisterInflatedUt() {
  return riskmpc::RegisterPropagator(
      "inflated_ut", [](const riskmpc::PropagatorOptions& options) {
        std::string error;
        std::unique_ptr<riskmpc::Propagator> ut =
            riskmpc::CreatePropagator("ut", options, &error);
        if (ut == nullptr) return std::unique_ptr<riskmpc::Propagator>();
        return std::unique_ptr<riskmpc::Propagator>(
            new InflatedUtPropagator(std::move(ut), /*factor=*/4.0));
      });
}

}  // namespace

int main(int argc, char** argv) {
  int steps = 60;
  if (argc > 1 && std::string(argv[1]).rfind("--steps=", 0) == 0) {
    steps = std::atoi(argv[1] + 8);
  }
  if (!RegisterInflatedUt()) {
    std::cerr << "the name inflated_ut is taken\n";
    return 1;
  }

  // A direct check before the closed loop: the forecast of the wrapper is
  // the UT forecast with four times the covariance (twice the 1-sigma
  // ellipse), through a hand-made constant-velocity obstacle model.
  class ConstantVelocity final : public riskmpc::StochasticModel {
   public:
    int NumInputs() const override { return 4; }
    int NumOutputs() const override { return 4; }
    bool Predict(const double* x, double* mean, double* variance,
                 double* mean_jacobian,
                 double* variance_jacobian) const override {
      // xi = [x, y, phi, v]: one step of 0.1 s along the heading, with a
      // fixed variance of 0.01 per output.
      const double c = std::cos(x[2]), s = std::sin(x[2]);
      if (mean != nullptr) {
        mean[0] = x[0] + 0.1 * x[3] * c;
        mean[1] = x[1] + 0.1 * x[3] * s;
        mean[2] = x[2];
        mean[3] = x[3];
      }
      if (variance != nullptr) {
        for (int i = 0; i < 4; ++i) variance[i] = 0.01;
      }
      if (mean_jacobian != nullptr) {
        Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>> j(
            mean_jacobian);
        j.setIdentity();
        j(0, 2) = -0.1 * x[3] * s;
        j(0, 3) = 0.1 * c;
        j(1, 2) = 0.1 * x[3] * c;
        j(1, 3) = 0.1 * s;
      }
      if (variance_jacobian != nullptr) {
        for (int i = 0; i < 16; ++i) variance_jacobian[i] = 0.0;
      }
      return true;
    }
  };
  std::string error;
  auto ut =
      riskmpc::CreatePropagator("ut", riskmpc::PropagatorOptions(), &error);
  auto inflated = riskmpc::CreatePropagator(
      "inflated_ut", riskmpc::PropagatorOptions(), &error);
  if (ut == nullptr || inflated == nullptr) {
    std::cerr << error << "\n";
    return 1;
  }
  ConstantVelocity model;
  riskmpc::ObstacleState xi0;
  xi0 << 1.75, 20.0, M_PI / 2, 3.0;
  riskmpc::ObstacleForecast a, b;
  if (!ut->ForecastObstacle(model, xi0, 10, &a, &error) ||
      !inflated->ForecastObstacle(model, xi0, 10, &b, &error)) {
    std::cerr << error << "\n";
    return 1;
  }
  const double ratio = b.covariances[10].trace() / a.covariances[10].trace();
  std::cout << "forecast covariance ratio at k = 10: " << ratio << "\n";
  if (std::abs(ratio - 4.0) > 1e-12 || a.covariances[10].trace() <= 0.0) {
    std::cerr << "the forecast was not inflated fourfold\n";
    return 1;
  }

  // The closed loop, by method string.
  riskmpc::MethodSpec spec;
  if (!riskmpc::ParseMethod("inflated_ut/dr_cvar_bound/ceres_al", &spec,
                            &error)) {
    std::cerr << error << "\n";
    return 1;
  }
  auto controller = riskmpc::CreateController(spec, &error);
  std::optional<riskmpc::Scenario> scenario =
      riskmpc::LoadScenario("intersection_left_turn", &error);
  if (controller == nullptr || !scenario) {
    std::cerr << error << "\n";
    return 1;
  }
  riskmpc::RunOptions options;
  options.seed = 2;
  options.steps = steps;
  riskmpc::RunMetrics metrics;
  if (!riskmpc::RunClosedLoop(*scenario, controller.get(), options, &metrics,
                              &error)) {
    std::cerr << error << "\n";
    return 1;
  }
  std::cout << spec.name << ": " << metrics.Summary() << "\n";
  return metrics.steps == steps && std::isfinite(metrics.total_cost) &&
                 !metrics.collided
             ? 0
             : 1;
}
