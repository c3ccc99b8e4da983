// The closed-loop runner and the metrics of the paper's Table I and more:
// closed-loop total cost sum_t ||x_t - p_t||_Q^2 + ||du_t||_R^2 (Q =
// diag(1, 1, 0, 0.2), R = diag(1.5, 3)), maximum true safety loss
// max_t r^2 - ||C (x_t - xi_t)||^2, collision flag and time, minimum
// distance, lane-limit violations, progress along the path, per-stage
// controller time, and an optional trajectory log (JSON lines) for plots.
//
//   riskmpc::PathFollower controller;
//   riskmpc::RunOptions options;
//   options.seed = 3;
//   std::string error;
//   riskmpc::RunMetrics m;
//   riskmpc::RunClosedLoop(scenario, &controller, options, &m, &error);
//   std::cout << m.Summary() << "\n";
#ifndef RISKMPC_CORE_CLOSED_LOOP_H_
#define RISKMPC_CORE_CLOSED_LOOP_H_

#include <cstdint>
#include <string>
#include <vector>

#include "riskmpc/core/controller.h"
#include "riskmpc/core/scenario.h"

namespace riskmpc {

struct RunOptions {
  uint64_t seed = 0;
  int steps = -1;                  // -1: the scenario's length
  bool stop_on_collision = false;  // the paper's runs end at a collision
  std::string trajectory_path;     // JSON lines per step; empty: none
  InputLimits limits;
  Eigen::Vector4d q_diag = Eigen::Vector4d(1.0, 1.0, 0.0, 0.2);
  Eigen::Vector2d r_diag = Eigen::Vector2d(1.5, 3.0);
  bool IsValid(std::string* error) const;
};

struct RunMetrics {
  uint64_t seed = 0;
  int steps = 0;
  double total_cost = 0.0;
  bool collided = false;
  double collision_time = -1.0;  // first collision [s], -1 if none
  double max_safety_loss = 0.0;  // over time and agents [m^2]
  double min_distance = 0.0;     // centre to centre [m]
  int lane_violation_steps = 0;
  double max_lane_violation = 0.0;  // [m] beyond the lateral limits
  double progress = 0.0;            // arc length along the path [m]
  std::vector<double> stage_time_ms;
  int fallback_stages = 0;
  int infeasible_stages = 0;
  int replaced_controls = 0;   // non-finite or out-of-limit outputs replaced
  double max_violation = 0.0;  // max over stages of solver violations
  std::string Summary() const;
};

bool RunClosedLoop(const Scenario& scenario, Controller* controller,
                   const RunOptions& options, RunMetrics* metrics,
                   std::string* error);

}  // namespace riskmpc

#endif  // RISKMPC_CORE_CLOSED_LOOP_H_
