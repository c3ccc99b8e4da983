// The uncertainty-propagation plugin family: from the current state, the
// control sequence and the obstacle forecast to, per stage, the ego mean and
// covariance and the weighted safety-loss sample set, each with its
// sensitivity to the control sequence.
//
// A propagator is immutable configuration; Propagate() writes into a
// caller-owned Propagation that is reused from call to call (the workspace),
// so a controller allocates once and two controllers can run on two threads.
//
//   std::string error;
//   auto ut = riskmpc::CreatePropagator("ut", riskmpc::PropagatorOptions(),
//                                       &error);
//   riskmpc::PropagationProblem problem = ...;
//   riskmpc::Propagation out;
//   ut->Propagate(problem, controls, /*with_sensitivities=*/true, &out,
//   &error); double l0 = out.stages[3].losses[0].values[0];
#ifndef RISKMPC_PROPAGATION_PROPAGATOR_H_
#define RISKMPC_PROPAGATION_PROPAGATOR_H_

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "riskmpc/core/differentiable_model.h"
#include "riskmpc/core/stochastic_model.h"
#include "riskmpc/core/types.h"
#include "riskmpc/propagation/loss_samples.h"

namespace riskmpc {

// Predicted obstacle distribution for stages k = 0..K (k = 0 is the observed
// state with zero covariance). Computed outside the optimizer, once per
// control step.
struct ObstacleForecast {
  std::vector<ObstacleState> means;
  std::vector<StateMatrix> covariances;
  int horizon() const { return static_cast<int>(means.size()) - 1; }
};

// Everything fixed during one solve.
struct PropagationProblem {
  // Nominal dynamics f: [x (4), u (2)] -> x+ (4). Required.
  const DifferentiableModel* nominal = nullptr;
  // Learned residual g: [x (4), u (2)] -> mean and variance (4). Null: no
  // learning (deterministic prediction).
  const StochasticModel* residual = nullptr;
  // Safety loss l: [x (4), xi (4)] -> 1, e.g. r^2 - ||C (x - xi)||^2.
  const DifferentiableModel* loss = nullptr;
  // One forecast per obstacle, each covering at least the horizon.
  std::vector<ObstacleForecast> obstacles;
  EgoState x0 = EgoState::Zero();
  int horizon = 30;  // K
};

// Prediction at one stage k (k = 0..K).
struct StagePrediction {
  EgoState mean = EgoState::Zero();
  StateMatrix covariance = StateMatrix::Zero();
  // d mean / d U, 4 x (2K); U = [u_0; u_1; ...; u_{K-1}].
  RowMatrix mean_jacobian;
  // d vec(covariance) / d U, 16 x (2K), column-major vec. Filled by
  // propagators that carry a covariance; empty otherwise.
  RowMatrix covariance_jacobian;
  // One loss sample set per obstacle, and d values / d U (n_samples x 2K).
  std::vector<LossSamples> losses;
  std::vector<RowMatrix> loss_jacobians;
};

struct Propagation {
  std::vector<StagePrediction> stages;  // K + 1 entries
};

struct PropagatorOptions {
  // Unscented transform: point set "scaled" (alpha, beta, kappa),
  // "symmetric" (lambda) or "cubature".
  std::string ut_point_set = "scaled";
  double ut_alpha = 1.0;   // spread of the scaled set
  double ut_beta = 2.0;    // prior-knowledge term (2 is optimal for Gaussians)
  double ut_kappa = 0.0;   // secondary scaling
  double ut_lambda = 1.0;  // symmetric set: n + lambda scaling
  // Monte Carlo: particles and the seed of the common random numbers.
  int mc_particles = 200;
  unsigned mc_seed = 1;
  bool IsValid(std::string* error) const;
};

class Propagator {
 public:
  virtual ~Propagator() = default;
  virtual std::string name() const = 0;

  // Propagates the ego over the horizon for controls U (K x 2, row k = u_k)
  // and builds the loss sample sets against every obstacle forecast. With
  // with_sensitivities false, the Jacobian members are left empty. Returns
  // false with *error set on bad input or numerical failure.
  virtual bool Propagate(const PropagationProblem& problem,
                         const Eigen::MatrixX2d& controls,
                         bool with_sensitivities, Propagation* out,
                         std::string* error) const = 0;

  // Forecasts an obstacle over `horizon` stages from xi0 through a learned
  // transition model xi+ ~ N(mean(xi), diag(variance(xi))), starting from
  // zero covariance. Called once per control step, outside the optimizer.
  virtual bool ForecastObstacle(const StochasticModel& transition,
                                const ObstacleState& xi0, int horizon,
                                ObstacleForecast* out,
                                std::string* error) const = 0;
};

using PropagatorFactory =
    std::function<std::unique_ptr<Propagator>(const PropagatorOptions&)>;

// Registry of propagators by name ("ut", "linearization", "montecarlo", and
// any registered by the user). Built-ins are registered on first use.
std::unique_ptr<Propagator> CreatePropagator(const std::string& name,
                                             const PropagatorOptions& options,
                                             std::string* error);
bool RegisterPropagator(const std::string& name, PropagatorFactory factory);
std::vector<std::string> PropagatorNames();

}  // namespace riskmpc

#endif  // RISKMPC_PROPAGATION_PROPAGATOR_H_
