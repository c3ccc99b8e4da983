// The controller interface of the closed loop: the observation history in,
// one control and a per-stage report out. MPC presets (solvers/), the
// path follower (core/) and user controllers all implement it.
//
//   class MyController : public riskmpc::Controller {
//    public:
//     std::string name() const override { return "mine"; }
//     bool Reset(const riskmpc::Scenario& s, std::string* error) override;
//     riskmpc::Input Compute(const std::vector<riskmpc::Observation>& history,
//                            riskmpc::StageReport* report) override;
//   };
#ifndef RISKMPC_CORE_CONTROLLER_H_
#define RISKMPC_CORE_CONTROLLER_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "riskmpc/core/scenario.h"
#include "riskmpc/core/simulator.h"
#include "riskmpc/core/types.h"

namespace riskmpc {

// Predicted obstacle positions (means and 2x2 covariances) for plots.
struct PredictedObstacle {
  std::vector<Point2> means;
  std::vector<Eigen::Matrix2d> covariances;
};

struct StageReport {
  double solve_time_s = 0.0;  // controller wall time for this stage
  // Where solve_time_s went, for controllers that learn and optimise (wall
  // time; zero for a phase not run): the window update with any
  // hyperparameter refits, the obstacle forecast, and the solver's Solve.
  // The rest is the stage's set-up and the checks of the returned plan.
  double learn_time_s = 0.0;
  double forecast_time_s = 0.0;
  double solver_time_s = 0.0;
  // Within solver_time_s: the model evaluations, and the solver's own
  // linear algebra (-1 where it is not reported, as for a stage that falls
  // back before solving); see SolverSummary.
  double evaluation_time_s = 0.0;
  double linear_solver_time_s = -1.0;
  int iterations = 0;
  int evaluations = 0;  // model evaluations (propagations) by the solve
  int jacobian_evaluations = 0;  // those of them with sensitivities
  std::string termination;       // solver termination, or "none"
  double max_violation = 0.0;    // of the solved problem's constraints
  bool fallback = false;         // the fallback control was applied
  bool infeasible = false;       // the plan violates its risk constraints
  bool learning = false;         // learned models were used this stage
  std::string message;
  std::vector<EgoState> predicted_ego;  // means, k = 0..K
  std::vector<PredictedObstacle> predicted_obstacles;
  std::vector<double> predicted_risk;  // rho_k, k = 1..K
};

class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string name() const = 0;
  // Prepares for a new run of the scenario; false with *error on bad
  // configuration.
  virtual bool Reset(const Scenario& scenario, std::string* error) = 0;
  // history.back() is the current observation. Must return finite inputs
  // within the input limits (the runner checks and replaces any that are
  // not, counting them as fallbacks).
  virtual Input Compute(const std::vector<Observation>& history,
                        StageReport* report) = 0;
};

// Input limits of the paper (Sec. V-A).
struct InputLimits {
  double max_accel = 3.0;        // |a| [m/s^2]
  double max_steer = 1.22;       // |delta| [rad]
  double max_steer_rate = 0.05;  // |delta_t - delta_{t-1}| [rad per step]
  bool IsValid(std::string* error) const;
  // Clamps u into the limits given the previous input.
  Input Clamp(const Input& u, const Input& previous) const;
  bool Contains(const Input& u, const Input& previous, double tol = 1e-9) const;
};

}  // namespace riskmpc

#endif  // RISKMPC_CORE_CONTROLLER_H_
