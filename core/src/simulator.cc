#include "riskmpc/core/simulator.h"

#include <algorithm>
#include <cmath>

namespace riskmpc {
namespace {

// Splits one seed into independent streams (SplitMix64 finaliser).
uint64_t Mix(uint64_t seed, uint64_t stream) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Standard normal from two 53-bit uniforms (Box-Muller), the same on every
// platform, unlike std::normal_distribution.
double Gaussian(std::mt19937_64& rng) {
  const double u1 = (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53;
  const double u2 = static_cast<double>(rng() >> 11) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

VehiclePlantParams WithBody(VehiclePlantParams p, const Scenario& s) {
  p.length = s.ego.length;
  p.width = s.ego.width;
  return p;
}

}  // namespace

Agent::Agent(const AgentSpec& spec, uint64_t seed) : spec_(spec), rng_(seed) {
  route_ = spec_.route.Build(rng_);
  nominal_speed_ = spec_.speed.Sample(rng_);
  start_time_ = spec_.start_time.Sample(rng_);
  s_ = spec_.start_offset.Sample(rng_);
  speed_ = start_time_ > 0.0 ? 0.0 : nominal_speed_;
}

double Agent::TargetSpeed(double time) const {
  if (time < start_time_) return 0.0;
  double v = nominal_speed_;
  for (const SpeedWindow& w : spec_.speed_windows) {
    if (time >= w.from && time < w.to) v = w.speed;
  }
  return v;
}

void Agent::Step(double time, double dt) {
  // Ornstein-Uhlenbeck speed noise with stationary std speed_noise_std.
  const double a = std::exp(-dt / spec_.speed_noise_tau);
  noise_ = a * noise_ +
           spec_.speed_noise_std * std::sqrt(1.0 - a * a) * Gaussian(rng_);
  const double target = TargetSpeed(time);
  const double wanted = target > 0.0 ? std::max(0.0, target + noise_) : 0.0;
  const double dv = std::clamp(wanted - speed_, -spec_.accel_limit * dt,
                               spec_.accel_limit * dt);
  const double v_next = speed_ + dv;
  s_ += 0.5 * (speed_ + v_next) * dt;
  speed_ = v_next;
}

ObstacleState Agent::state() const {
  const Point2 p = route_.PointAt(s_);
  return ObstacleState(p.x(), p.y(), route_.HeadingAt(s_), speed_);
}

OrientedBox Agent::box() const {
  const ObstacleState x = state();
  return OrientedBox{x.head<2>(), x[kPhi], spec_.length, spec_.width};
}

Simulator::Simulator(const Scenario& scenario, uint64_t seed,
                     VehiclePlantParams plant)
    : scenario_(scenario),
      plant_(WithBody(plant, scenario)),
      noise_rng_(Mix(seed, 0)) {
  plant_.Reset(scenario_.ego.start);
  for (size_t i = 0; i < scenario_.agents.size(); ++i) {
    agents_.emplace_back(scenario_.agents[i], Mix(seed, i + 1));
  }
}

Observation Simulator::Observe() {
  Observation obs;
  obs.step = step_;
  obs.time = time();
  obs.ego = plant_.Observe();
  obs.last_input = last_input_;
  const double sd = scenario_.observation_noise_std;
  if (sd > 0.0) {
    obs.ego[kX] += sd * Gaussian(noise_rng_);
    obs.ego[kY] += sd * Gaussian(noise_rng_);
  }
  for (const Agent& a : agents_) {
    ObstacleState x = a.state();
    if (sd > 0.0) {
      x[kX] += sd * Gaussian(noise_rng_);
      x[kY] += sd * Gaussian(noise_rng_);
    }
    obs.obstacles.push_back(x);
  }
  return obs;
}

void Simulator::Step(const Input& u) {
  plant_.Step(u, scenario_.ts);
  last_input_ = u;
  for (Agent& a : agents_) a.Step(time(), scenario_.ts);
  ++step_;
}

OrientedBox Simulator::EgoBox() const {
  const EgoState x = plant_.Observe();
  return OrientedBox{x.head<2>(), x[kPhi], plant_.params().length,
                     plant_.params().width};
}

bool Simulator::InCollision() const {
  const OrientedBox ego = EgoBox();
  for (const Agent& a : agents_) {
    if (BoxesOverlap(ego, a.box())) return true;
  }
  return false;
}

}  // namespace riskmpc
