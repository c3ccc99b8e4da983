// Scenarios: road, ego reference path, agents and their randomness, safety
// radius and length, loaded from a YAML file shipped with the library (by
// name) or from any path. docs/scenarios.md documents the format and the
// four shipped scenarios.
//
//   std::string error;
//   std::optional<riskmpc::Scenario> s =
//       riskmpc::LoadScenario("intersection_left_turn", &error);
//   if (!s) { std::cerr << error << "\n"; }   // names file, key and line
#ifndef RISKMPC_CORE_SCENARIO_H_
#define RISKMPC_CORE_SCENARIO_H_

#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "riskmpc/core/geometry.h"
#include "riskmpc/core/types.h"

namespace riskmpc {

// A number that is either fixed or drawn uniformly per run.
struct RandomValue {
  double low = 0.0;
  double high = 0.0;  // low == high: fixed
  static RandomValue Fixed(double v) { return {v, v}; }
  bool is_random() const { return high > low; }
  double Sample(std::mt19937_64& rng) const;
};

// One piece of a route, laid from the end of the previous one.
struct RouteSegment {
  enum class Type { kStraight, kArc, kLaneChange };
  Type type = Type::kStraight;
  RandomValue length;     // straight, lane change: along the route [m]
  RandomValue radius;     // arc [m]
  RandomValue angle_deg;  // arc: positive turns left [deg]
  RandomValue offset;     // lane change: lateral shift, positive left [m]
};

struct RouteSpec {
  Point2 start = Point2::Zero();
  double heading_deg = 0.0;
  std::vector<RouteSegment> segments;
  // Lays the route with the random values drawn from rng (fixed values
  // ignore it), sampled every `resolution` metres.
  Polyline Build(std::mt19937_64& rng, double resolution = 0.1) const;
};

// A stretch of time in which an agent targets another speed.
struct SpeedWindow {
  double from = 0.0;   // [s]
  double to = 0.0;     // [s]
  double speed = 0.0;  // [m/s]
};

struct AgentSpec {
  std::string name;
  std::string kind = "car";  // "car" or "pedestrian" (documentation, plots)
  double length = 4.69;
  double width = 1.85;
  RouteSpec route;
  RandomValue speed;             // nominal speed along the route [m/s]
  double speed_noise_std = 0.0;  // stationary std of the speed noise [m/s]
  double speed_noise_tau = 1.0;  // its correlation time [s]
  std::vector<SpeedWindow> speed_windows;
  RandomValue start_time;    // the agent stands still until then [s]
  RandomValue start_offset;  // initial arc length along the route [m]
  double accel_limit = 3.0;  // speed changes are rate limited [m/s^2]
};

struct EgoSpec {
  EgoState start = EgoState::Zero();
  double length = 4.69;
  double width = 1.85;
  RouteSpec path;                 // reference path (lane centre)
  double reference_speed = 5.0;   // [m/s]
  double waypoint_spacing = 0.5;  // [m]
};

struct RoadSpec {
  // Allowed lateral offset of the ego from its reference path, positive to
  // the left [m]: the lane limits, used as state constraints and counted as
  // violations in the metrics.
  double right_limit = -1.75;
  double left_limit = 1.75;
  // Lines drawn in plots (lane edges, centre lines); no effect on dynamics.
  std::vector<std::vector<Point2>> lines;
};

struct Scenario {
  std::string name;
  std::string description;
  std::string source;  // file it came from
  double ts = 0.1;
  int steps = 400;
  // Safety radius r of the loss r^2 - ||p_ego - p_obs||^2. Negative in the
  // file as `auto`: the sum of the ego's and each agent's half-diagonals
  // (the largest over agents).
  double safety_radius = -1.0;
  double observation_noise_std = 0.0;  // position noise of observations [m]
  EgoSpec ego;
  RoadSpec road;
  std::vector<AgentSpec> agents;

  double SafetyRadius() const;
  bool IsValid(std::string* error) const;
};

// Loads from a path (anything ending in .yaml/.yml or containing '/') or a
// shipped scenario name. On failure returns nullopt and sets *error to a
// message naming the file, the key and the line.
std::optional<Scenario> LoadScenario(const std::string& name_or_path,
                                     std::string* error);
std::optional<Scenario> ParseScenario(const std::string& yaml_text,
                                      const std::string& source,
                                      std::string* error);
// YAML text that ParseScenario reads back to an equal scenario.
std::string ScenarioToYaml(const Scenario& scenario);
// Names of the shipped scenarios, sorted.
std::vector<std::string> ShippedScenarioNames();
// Directory searched for shipped scenarios: $RISKMPC_SCENARIO_DIR when set,
// else the source tree, else the configured install tree, else
// ../share/riskmpc/scenarios next to the running program (a moved install).
std::string ScenarioDirectory();

}  // namespace riskmpc

#endif  // RISKMPC_CORE_SCENARIO_H_
