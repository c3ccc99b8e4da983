// Tutorial 3 (docs/tutorials/write_scenario.md): load a scenario file, check
// it, and drive it with the obstacle-blind path follower.
//
//   docs_write_scenario docs/examples/slow_truck.yaml
#include <cmath>
#include <iostream>
#include <optional>
#include <string>

#include "riskmpc/core/closed_loop.h"
#include "riskmpc/core/path_follower.h"
#include "riskmpc/core/scenario.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: docs_write_scenario FILE.yaml\n";
    return 2;
  }
  std::string error;
  // A path (anything ending in .yaml or containing '/') loads the file; a
  // bare name loads a shipped scenario.
  std::optional<riskmpc::Scenario> scenario =
      riskmpc::LoadScenario(argv[1], &error);
  if (!scenario) {
    std::cerr << error << "\n";  // names the file, the line and the key
    return 1;
  }
  std::cout << scenario->name << ": " << scenario->description << "\n"
            << "  safety radius " << scenario->SafetyRadius() << " m, "
            << scenario->agents.size() << " agent(s), " << scenario->steps
            << " steps\n";

  // Mistakes are reported, not crashed on: the same text with a misspelt key.
  std::optional<riskmpc::Scenario> bad =
      riskmpc::ParseScenario("name: typo\nstepz: 10\n", "typo.yaml", &error);
  if (bad || error.find("stepz") == std::string::npos) {
    std::cerr << "a misspelt key was not reported\n";
    return 1;
  }
  std::cout << "  a misspelt key gives: " << error << "\n";

  // Two seeds: the truck's start and speed are drawn per seed.
  for (uint64_t seed : {0, 1}) {
    riskmpc::PathFollower follower;
    riskmpc::RunOptions options;
    options.seed = seed;
    riskmpc::RunMetrics m;
    if (!riskmpc::RunClosedLoop(*scenario, &follower, options, &m, &error)) {
      std::cerr << error << "\n";
      return 1;
    }
    std::cout << "  " << m.Summary() << "\n";
    // The follower ignores the truck: it closes in (a positive safety loss)
    // while progressing along the bend.
    if (m.steps != scenario->steps || !(m.progress > 20.0) ||
        !(m.max_safety_loss > 0.0)) {
      std::cerr << "unexpected run for seed " << seed << "\n";
      return 1;
    }
  }
  return 0;
}
