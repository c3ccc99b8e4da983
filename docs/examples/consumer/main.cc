// A program outside the riskmpc tree: lists the registered plugins, checks
// that every preset method parses and runs the path follower on a shipped
// scenario, through the installed headers and libraries.
#include <iostream>
#include <optional>
#include <string>

#include "riskmpc/core/closed_loop.h"
#include "riskmpc/core/path_follower.h"
#include "riskmpc/core/scenario.h"
#include "riskmpc/propagation/propagator.h"
#include "riskmpc/risk/risk_measure.h"
#include "riskmpc/solvers/methods.h"
#include "riskmpc/solvers/nlp_solver.h"

namespace {
void PrintList(const char* what, const std::vector<std::string>& names) {
  std::cout << what << ":";
  for (const std::string& n : names) std::cout << " " << n;
  std::cout << "\n";
}
}  // namespace

int main() {
  PrintList("propagators", riskmpc::PropagatorNames());
  PrintList("risk measures", riskmpc::RiskMeasureNames());
  PrintList("solvers", riskmpc::NlpSolverNames());
  PrintList("presets", riskmpc::PresetNames());
  PrintList("scenarios", riskmpc::ShippedScenarioNames());
  std::cout << "scenario directory: " << riskmpc::ScenarioDirectory() << "\n";

  std::string error;
  for (const std::string& preset : riskmpc::PresetNames()) {
    riskmpc::MethodSpec spec;
    if (!riskmpc::ParseMethod(preset, &spec, &error)) {
      std::cerr << error << "\n";
      return 1;
    }
  }
  std::optional<riskmpc::Scenario> scenario =
      riskmpc::LoadScenario("intersection_left_turn", &error);
  if (!scenario) {
    std::cerr << error << "\n";
    return 1;
  }
  riskmpc::PathFollower follower;
  riskmpc::RunOptions options;
  options.steps = 50;
  riskmpc::RunMetrics metrics;
  if (!riskmpc::RunClosedLoop(*scenario, &follower, options, &metrics,
                              &error)) {
    std::cerr << error << "\n";
    return 1;
  }
  std::cout << "path follower on " << scenario->name << ": "
            << metrics.Summary() << "\n";
  return metrics.steps == 50 ? 0 : 1;
}
