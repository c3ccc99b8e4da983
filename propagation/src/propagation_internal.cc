#include "propagation_internal.h"

#include <cmath>
#include <string>

namespace riskmpc {
namespace internal {

bool EvalEgo(const EgoModels& m, const double* xu, double* y, double* jac,
             double* var, double* var_jac) {
  double fy[4];
  if (!m.nominal->Evaluate(xu, y ? y : fy, jac)) return false;
  if (m.residual == nullptr) {
    if (var) {
      for (int i = 0; i < 4; ++i) var[i] = 0.0;
    }
    if (var_jac) {
      for (int i = 0; i < 24; ++i) var_jac[i] = 0.0;
    }
    return true;
  }
  double gm[4], gj[24];
  if (!m.residual->Predict(xu, y ? gm : nullptr, var, jac ? gj : nullptr,
                           var_jac)) {
    return false;
  }
  if (y) {
    for (int i = 0; i < 4; ++i) y[i] += gm[i];
  }
  if (jac) {
    for (int i = 0; i < 24; ++i) jac[i] += gj[i];
  }
  if (var) {
    for (int i = 0; i < 4; ++i) {
      if (!(var[i] >= 0.0) || !std::isfinite(var[i])) return false;
    }
  }
  return true;
}

namespace {

bool Fail(std::string* error, const std::string& message) {
  if (error) *error = message;
  return false;
}

std::string Str(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

}  // namespace

bool ValidateProblem(const PropagationProblem& problem,
                     const Eigen::MatrixX2d& controls, std::string* error) {
  if (problem.nominal == nullptr) {
    return Fail(error, "PropagationProblem.nominal is null");
  }
  if (problem.nominal->NumInputs() != kStateDim + kInputDim ||
      problem.nominal->NumOutputs() != kStateDim) {
    return Fail(error, "PropagationProblem.nominal must map 6 -> 4, got " +
                           std::to_string(problem.nominal->NumInputs()) +
                           " -> " +
                           std::to_string(problem.nominal->NumOutputs()));
  }
  if (problem.residual != nullptr &&
      (problem.residual->NumInputs() != kStateDim + kInputDim ||
       problem.residual->NumOutputs() != kStateDim)) {
    return Fail(error, "PropagationProblem.residual must map 6 -> 4, got " +
                           std::to_string(problem.residual->NumInputs()) +
                           " -> " +
                           std::to_string(problem.residual->NumOutputs()));
  }
  if (problem.horizon < 1) {
    return Fail(error, "PropagationProblem.horizon must be >= 1, got " +
                           std::to_string(problem.horizon));
  }
  if (controls.rows() != problem.horizon) {
    return Fail(error, "controls has " + std::to_string(controls.rows()) +
                           " rows for PropagationProblem.horizon " +
                           std::to_string(problem.horizon));
  }
  if (!controls.allFinite()) return Fail(error, "controls is not finite");
  if (!problem.x0.allFinite()) {
    return Fail(error, "PropagationProblem.x0 is not finite");
  }
  if (!problem.obstacles.empty()) {
    if (problem.loss == nullptr) {
      return Fail(error, "PropagationProblem.loss is null with " +
                             std::to_string(problem.obstacles.size()) +
                             " obstacles");
    }
    if (problem.loss->NumInputs() != kStateDim + kObstacleDim ||
        problem.loss->NumOutputs() != 1) {
      return Fail(error, "PropagationProblem.loss must map 8 -> 1, got " +
                             std::to_string(problem.loss->NumInputs()) +
                             " -> " +
                             std::to_string(problem.loss->NumOutputs()));
    }
  }
  for (size_t j = 0; j < problem.obstacles.size(); ++j) {
    const ObstacleForecast& f = problem.obstacles[j];
    // Built only on failure: validation runs on every call.
    auto name = [j] {
      return "PropagationProblem.obstacles[" + std::to_string(j) + "]";
    };
    if (f.horizon() < problem.horizon ||
        f.covariances.size() != f.means.size()) {
      return Fail(error, name() + " has " + std::to_string(f.means.size()) +
                             " means and " +
                             std::to_string(f.covariances.size()) +
                             " covariances, needs " +
                             std::to_string(problem.horizon + 1) + " each");
    }
    for (int k = 0; k <= problem.horizon; ++k) {
      if (!f.means[k].allFinite() || !f.covariances[k].allFinite()) {
        return Fail(error,
                    name() + " is not finite at stage " + std::to_string(k));
      }
      for (int i = 0; i < 4; ++i) {
        if (f.covariances[k](i, i) < 0.0) {
          return Fail(error, name() + ".covariances[" + std::to_string(k) +
                                 "] has negative variance " +
                                 Str(f.covariances[k](i, i)));
        }
      }
    }
  }
  return true;
}

bool StartObstacleForecast(const StochasticModel& transition,
                           const ObstacleState& xi0, int horizon,
                           ObstacleForecast* out, std::string* error) {
  if (transition.NumInputs() != kObstacleDim ||
      transition.NumOutputs() != kObstacleDim) {
    return Fail(error, "obstacle transition must map 4 -> 4, got " +
                           std::to_string(transition.NumInputs()) + " -> " +
                           std::to_string(transition.NumOutputs()));
  }
  if (horizon < 1) {
    return Fail(error, "obstacle forecast horizon must be >= 1, got " +
                           std::to_string(horizon));
  }
  if (!xi0.allFinite()) return Fail(error, "obstacle state xi0 is not finite");
  out->means.resize(horizon + 1);
  out->covariances.resize(horizon + 1);
  out->means[0] = xi0;
  out->covariances[0].setZero();
  return true;
}

bool FinishObstacleStage(int k, const ObstacleState& mean, const StateMatrix& P,
                         ObstacleForecast* out, std::string* error) {
  if (!mean.allFinite() || !P.allFinite()) {
    return Fail(error, "non-finite obstacle forecast at stage " +
                           std::to_string(k + 1));
  }
  out->means[k + 1] = mean;
  out->covariances[k + 1] = 0.5 * (P + P.transpose());
  return true;
}

bool ObstacleTransitionFailed(int k, std::string* error) {
  return Fail(error,
              "obstacle transition failed at stage " + std::to_string(k));
}

void ResizeOutput(int horizon, int num_obstacles, int num_samples,
                  bool with_sensitivities, bool with_covariance,
                  Propagation* out) {
  const int nu = 2 * horizon;
  if (static_cast<int>(out->stages.size()) != horizon + 1) {
    out->stages.resize(horizon + 1);
  }
  for (StagePrediction& st : out->stages) {
    if (static_cast<int>(st.losses.size()) != num_obstacles) {
      st.losses.resize(num_obstacles);
    }
    for (LossSamples& ls : st.losses) {
      ls.values.resize(num_samples);
      ls.mean_weights.resize(num_samples);
      ls.cov_weights.resize(num_samples);
    }
    if (with_sensitivities) {
      st.mean_jacobian.resize(kStateDim, nu);
      if (with_covariance) {
        st.covariance_jacobian.resize(kStateDim * kStateDim, nu);
      } else {
        st.covariance_jacobian.resize(0, 0);
      }
      if (static_cast<int>(st.loss_jacobians.size()) != num_obstacles) {
        st.loss_jacobians.resize(num_obstacles);
      }
      for (RowMatrix& lj : st.loss_jacobians) lj.resize(num_samples, nu);
    } else {
      st.mean_jacobian.resize(0, 0);
      st.covariance_jacobian.resize(0, 0);
      st.loss_jacobians.clear();
    }
  }
  if (with_sensitivities) {
    StagePrediction& s0 = out->stages[0];
    s0.mean_jacobian.setZero();
    if (with_covariance) s0.covariance_jacobian.setZero();
  }
}

UnscentedTransform::Options UnscentedOptionsFrom(
    const PropagatorOptions& options) {
  UnscentedTransform::Options o;
  UnscentedTransform::PointSetFromString(options.ut_point_set, &o.point_set);
  o.alpha = options.ut_alpha;
  o.beta = options.ut_beta;
  o.kappa = options.ut_kappa;
  o.lambda = options.ut_lambda;
  return o;
}

}  // namespace internal
}  // namespace riskmpc
