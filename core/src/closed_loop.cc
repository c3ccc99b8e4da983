#include "riskmpc/core/closed_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "riskmpc/core/eigen_blocking.h"
#include "riskmpc/core/reference_path.h"
#include "riskmpc/core/simulator.h"

namespace riskmpc {

bool InputLimits::IsValid(std::string* error) const {
  if (!(max_accel > 0.0) || !(max_steer > 0.0) || !(max_steer_rate > 0.0)) {
    if (error)
      *error =
          "InputLimits: max_accel, max_steer and max_steer_rate must be > 0";
    return false;
  }
  return true;
}

Input InputLimits::Clamp(const Input& u, const Input& previous) const {
  Input out;
  out[kAccel] = std::clamp(u[kAccel], -max_accel, max_accel);
  const double lo = std::max(-max_steer, previous[kSteer] - max_steer_rate);
  const double hi = std::min(max_steer, previous[kSteer] + max_steer_rate);
  out[kSteer] = std::clamp(u[kSteer], std::min(lo, hi), std::max(lo, hi));
  return out;
}

bool InputLimits::Contains(const Input& u, const Input& previous,
                           double tol) const {
  return u.allFinite() && std::abs(u[kAccel]) <= max_accel + tol &&
         std::abs(u[kSteer]) <= max_steer + tol &&
         std::abs(u[kSteer] - previous[kSteer]) <= max_steer_rate + tol;
}

bool RunOptions::IsValid(std::string* error) const {
  if (steps < -1 || steps == 0) {
    if (error)
      *error =
          "RunOptions.steps must be -1 or >= 1, got " + std::to_string(steps);
    return false;
  }
  // !(w >= 0) also rejects NaN, which would make every total cost NaN.
  if (!(q_diag.array() >= 0.0).all() || !(r_diag.array() >= 0.0).all() ||
      !q_diag.allFinite() || !r_diag.allFinite()) {
    if (error) {
      std::ostringstream os;
      os << "RunOptions: Q and R weights must be finite and >= 0, got q_diag ["
         << q_diag.transpose() << "], r_diag [" << r_diag.transpose() << "]";
      *error = os.str();
    }
    return false;
  }
  return limits.IsValid(error);
}

std::string RunMetrics::Summary() const {
  char buf[512];
  double mean_ms = 0.0;
  for (double t : stage_time_ms) mean_ms += t;
  if (!stage_time_ms.empty()) mean_ms /= stage_time_ms.size();
  std::snprintf(
      buf, sizeof(buf),
      "seed %llu: %d steps, total cost %.1f, collided %s%s, max safety "
      "loss %.3f m^2, min distance %.2f m, lane violations %d (max "
      "%.2f m), progress %.1f m, %.3f ms per stage, fallbacks %d",
      static_cast<unsigned long long>(seed), steps, total_cost,
      collided ? "yes" : "no",
      collided ? (" at " + std::to_string(collision_time) + " s").c_str() : "",
      max_safety_loss, min_distance, lane_violation_steps, max_lane_violation,
      progress, mean_ms, fallback_stages);
  return buf;
}

namespace {

// Eigen's product blocking fixed before main (riskmpc/core/eigen_blocking.h).
[[maybe_unused]] const bool kEigenBlockingPinned = PinEigenBlocking();

nlohmann::json StateJson(const Eigen::Vector4d& x) {
  return {x[0], x[1], x[2], x[3]};
}

}  // namespace

bool RunClosedLoop(const Scenario& scenario, Controller* controller,
                   const RunOptions& options, RunMetrics* metrics,
                   std::string* error) {
  if (controller == nullptr || metrics == nullptr) {
    if (error) *error = "RunClosedLoop: null controller or metrics";
    return false;
  }
  if (!scenario.IsValid(error) || !options.IsValid(error)) return false;
  if (!controller->Reset(scenario, error)) return false;

  std::ofstream log;
  if (!options.trajectory_path.empty()) {
    log.open(options.trajectory_path);
    if (!log) {
      if (error)
        *error =
            "cannot write trajectory log '" + options.trajectory_path + "'";
      return false;
    }
  }

  Simulator sim(scenario, options.seed);
  const ReferencePath reference(scenario);
  const double r = scenario.SafetyRadius();
  const int steps = options.steps > 0 ? options.steps : scenario.steps;

  *metrics = RunMetrics();
  metrics->seed = options.seed;
  metrics->max_safety_loss = -std::numeric_limits<double>::infinity();
  metrics->min_distance = std::numeric_limits<double>::infinity();
  metrics->stage_time_ms.reserve(steps);

  std::vector<Observation> history;
  history.reserve(steps + 1);
  Input previous = Input::Zero();
  auto account_state = [&](const Observation& obs) {
    const EgoState x = sim.TrueEgo();
    for (const Agent& a : sim.agents()) {
      const double d = (x.head<2>() - a.state().head<2>()).norm();
      metrics->min_distance = std::min(metrics->min_distance, d);
      metrics->max_safety_loss =
          std::max(metrics->max_safety_loss, r * r - d * d);
    }
    const double lat = reference.Project(x).lateral;
    const double excess = std::max(lat - scenario.road.left_limit,
                                   scenario.road.right_limit - lat);
    if (excess > 0.0) {
      ++metrics->lane_violation_steps;
      metrics->max_lane_violation =
          std::max(metrics->max_lane_violation, excess);
    }
    if (!metrics->collided && sim.InCollision()) {
      metrics->collided = true;
      metrics->collision_time = obs.time;
    }
  };

  for (int t = 0; t < steps; ++t) {
    history.push_back(sim.Observe());
    const Observation& obs = history.back();
    account_state(obs);
    if (metrics->collided && options.stop_on_collision) break;

    StageReport report;
    const auto t0 = std::chrono::steady_clock::now();
    Input u = controller->Compute(history, &report);
    const double ms = std::chrono::duration<double, std::milli>(
                          std::chrono::steady_clock::now() - t0)
                          .count();
    if (!options.limits.Contains(u, previous, 1e-6)) {
      // Never send NaN or an out-of-limit command to the plant.
      ++metrics->replaced_controls;
      report.fallback = true;
      u = u.allFinite() ? options.limits.Clamp(u, previous)
                        : options.limits.Clamp(Input(-options.limits.max_accel,
                                                     previous[kSteer]),
                                               previous);
    }
    metrics->stage_time_ms.push_back(ms);
    metrics->fallback_stages += report.fallback ? 1 : 0;
    metrics->infeasible_stages += report.infeasible ? 1 : 0;
    metrics->max_violation =
        std::max(metrics->max_violation, report.max_violation);

    // Closed-loop cost at the observed true state.
    const EgoState x = sim.TrueEgo();
    const EgoState p = reference.Nearest(x);
    const Eigen::Vector4d e = x - p;
    const Input du = u - previous;
    metrics->total_cost += e.cwiseProduct(e).dot(options.q_diag) +
                           du.cwiseProduct(du).dot(options.r_diag);

    if (log) {
      nlohmann::json j;
      j["step"] = t;
      j["time"] = obs.time;
      j["ego"] = StateJson(x);
      j["input"] = {u[0], u[1]};
      j["obstacles"] = nlohmann::json::array();
      for (const Agent& a : sim.agents()) {
        const ObstacleState o = a.state();
        j["obstacles"].push_back({{"state", StateJson(o)},
                                  {"length", a.spec().length},
                                  {"width", a.spec().width}});
      }
      double loss = -std::numeric_limits<double>::infinity();
      for (const Agent& a : sim.agents()) {
        loss = std::max(
            loss, r * r - (x.head<2>() - a.state().head<2>()).squaredNorm());
      }
      j["safety_loss"] = std::isfinite(loss) ? loss : 0.0;
      j["stage_time_ms"] = ms;
      j["learn_ms"] = 1e3 * report.learn_time_s;
      j["forecast_ms"] = 1e3 * report.forecast_time_s;
      j["solver_ms"] = 1e3 * report.solver_time_s;
      j["evaluation_ms"] = 1e3 * report.evaluation_time_s;
      // -1: not reported (no solve ran this stage).
      j["linear_solver_ms"] = report.linear_solver_time_s < 0.0
                                  ? -1.0
                                  : 1e3 * report.linear_solver_time_s;
      j["fallback"] = report.fallback;
      j["learning"] = report.learning;
      j["termination"] = report.termination;
      j["iterations"] = report.iterations;
      j["evaluations"] = report.evaluations;
      j["jacobian_evaluations"] = report.jacobian_evaluations;
      j["message"] = report.message;
      j["predicted_ego"] = nlohmann::json::array();
      for (const EgoState& m : report.predicted_ego) {
        j["predicted_ego"].push_back({m[0], m[1]});
      }
      j["predicted_obstacles"] = nlohmann::json::array();
      for (const PredictedObstacle& po : report.predicted_obstacles) {
        nlohmann::json pj;
        pj["means"] = nlohmann::json::array();
        pj["covariances"] = nlohmann::json::array();
        for (size_t k = 0; k < po.means.size(); ++k) {
          pj["means"].push_back({po.means[k].x(), po.means[k].y()});
          const Eigen::Matrix2d& c = po.covariances[k];
          pj["covariances"].push_back({c(0, 0), c(0, 1), c(1, 1)});
        }
        j["predicted_obstacles"].push_back(pj);
      }
      j["predicted_risk"] = report.predicted_risk;
      log << j.dump() << "\n";
    }

    sim.Step(u);
    previous = u;
    metrics->steps = t + 1;
  }
  // Account for the final state too.
  if (!(metrics->collided && options.stop_on_collision)) {
    Observation last = sim.Observe();
    account_state(last);
  }
  metrics->progress = reference.Project(sim.TrueEgo()).s;
  if (!std::isfinite(metrics->min_distance)) metrics->min_distance = 0.0;
  if (!std::isfinite(metrics->max_safety_loss)) metrics->max_safety_loss = 0.0;
  return true;
}

}  // namespace riskmpc
