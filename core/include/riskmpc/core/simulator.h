// The simulator: steps the true ego plant and the scenario's agents at Ts
// from a seed (same seed, same run, bit for bit), observes their states
// (with optional position noise) and detects real collisions between
// oriented bounding boxes, separately from the safety loss.
//
//   riskmpc::Simulator sim(scenario, /*seed=*/7);
//   riskmpc::Observation obs = sim.Observe();
//   sim.Step(riskmpc::Input(0.0, 0.0));
//   bool hit = sim.InCollision();
#ifndef RISKMPC_CORE_SIMULATOR_H_
#define RISKMPC_CORE_SIMULATOR_H_

#include <cstdint>
#include <random>
#include <vector>

#include "riskmpc/core/geometry.h"
#include "riskmpc/core/scenario.h"
#include "riskmpc/core/types.h"
#include "riskmpc/core/vehicle_plant.h"

namespace riskmpc {

// One scripted agent: moves along its route (drawn per seed) with a speed
// that follows its nominal value, its speed windows and an Ornstein-Uhlenbeck
// noise, rate limited by accel_limit; stands still before start_time.
class Agent {
 public:
  Agent(const AgentSpec& spec, uint64_t seed);
  void Step(double time, double dt);
  // [x, y, heading, speed].
  ObstacleState state() const;
  OrientedBox box() const;
  const Polyline& route() const { return route_; }
  const AgentSpec& spec() const { return spec_; }
  double start_time() const { return start_time_; }
  double nominal_speed() const { return nominal_speed_; }

 private:
  double TargetSpeed(double time) const;
  AgentSpec spec_;
  std::mt19937_64 rng_;
  Polyline route_;
  double nominal_speed_ = 0.0;
  double start_time_ = 0.0;
  double s_ = 0.0;
  double speed_ = 0.0;
  double noise_ = 0.0;
};

struct Observation {
  int step = 0;
  double time = 0.0;
  EgoState ego = EgoState::Zero();
  Input last_input = Input::Zero();  // applied at the previous step
  std::vector<ObstacleState> obstacles;
};

class Simulator {
 public:
  Simulator(const Scenario& scenario, uint64_t seed,
            VehiclePlantParams plant = VehiclePlantParams());

  Observation Observe();
  // Applies u for one period Ts and advances the agents.
  void Step(const Input& u);
  bool InCollision() const;

  int step() const { return step_; }
  double time() const { return step_ * scenario_.ts; }
  EgoState TrueEgo() const { return plant_.Observe(); }
  OrientedBox EgoBox() const;
  const std::vector<Agent>& agents() const { return agents_; }
  const Scenario& scenario() const { return scenario_; }

 private:
  Scenario scenario_;
  VehiclePlant plant_;
  std::vector<Agent> agents_;
  std::mt19937_64 noise_rng_;
  int step_ = 0;
  Input last_input_ = Input::Zero();
};

}  // namespace riskmpc

#endif  // RISKMPC_CORE_SIMULATOR_H_
