// Tutorial 1, second half: the new measure in the closed loop, chosen by the
// method string "ut/gaussian_entropic/ceres_al" like any built-in.
//
//   docs_add_risk_measure [--steps=N] [--scenario=NAME|FILE.yaml]
#include "riskmpc/core/closed_loop.h"

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "riskmpc/core/scenario.h"
#include "riskmpc/risk/risk_measure.h"
#include "riskmpc/solvers/methods.h"

int main(int argc, char** argv) {
  int steps = 60;
  std::string scenario_name = "intersection_left_turn";
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("--steps=", 0) == 0) {
      steps = std::atoi(arg.c_str() + 8);
    } else if (arg.rfind("--scenario=", 0) == 0) {
      scenario_name = arg.substr(11);
    } else {
      std::cerr << "unknown argument '" << arg << "'\n";
      return 2;
    }
  }

  // The measure registered itself in gaussian_entropic.cc; it is created
  // by name like any built-in.
  std::string error;
  auto rho = riskmpc::CreateRiskMeasure("gaussian_entropic",
                                        riskmpc::RiskOptions(), &error);
  if (rho == nullptr) {
    std::cerr << error << "\n";
    return 1;
  }

  riskmpc::MethodSpec spec;
  if (!riskmpc::ParseMethod("ut/gaussian_entropic/ceres_al", &spec, &error)) {
    std::cerr << error << "\n";
    return 1;
  }
  std::unique_ptr<riskmpc::Controller> controller =
      riskmpc::CreateController(spec, &error);
  if (controller == nullptr) {
    std::cerr << error << "\n";
    return 1;
  }
  std::optional<riskmpc::Scenario> scenario =
      riskmpc::LoadScenario(scenario_name, &error);
  if (!scenario) {
    std::cerr << error << "\n";
    return 1;
  }

  riskmpc::RunOptions options;
  options.seed = 1;
  options.steps = steps;
  riskmpc::RunMetrics metrics;
  if (!riskmpc::RunClosedLoop(*scenario, controller.get(), options, &metrics,
                              &error)) {
    std::cerr << error << "\n";
    return 1;
  }
  std::cout << spec.name << " on " << scenario->name << ": "
            << metrics.Summary() << "\n";
  // The run must have driven the whole way with finite, admissible inputs
  // and without touching the lead car.
  if (metrics.steps != steps || !std::isfinite(metrics.total_cost) ||
      metrics.replaced_controls != 0 || metrics.collided) {
    std::cerr << "unexpected run: steps " << metrics.steps << ", cost "
              << metrics.total_cost << ", replaced controls "
              << metrics.replaced_controls << ", collided " << metrics.collided
              << "\n";
    return 1;
  }
  return 0;
}
