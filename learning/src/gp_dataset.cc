#include "riskmpc/learning/gp_dataset.h"

#include <cmath>

namespace riskmpc {

namespace {

double WrapAngle(double a) {
  const double two_pi = 2.0 * M_PI;
  a = std::fmod(a + M_PI, two_pi);
  if (a <= 0.0) a += two_pi;
  return a - M_PI;
}

bool Finite(const double* v, int n) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

}  // namespace

bool BuildResidualDataset(const std::vector<EgoState>& states,
                          const std::vector<Input>& inputs,
                          const DifferentiableModel& nominal, int window,
                          GpDataset* data, std::string* error) {
  const int t_total = static_cast<int>(inputs.size());
  if (t_total < 1 || static_cast<int>(states.size()) != t_total + 1) {
    if (error) {
      *error = "residual dataset needs T >= 1 inputs and T + 1 states, got " +
               std::to_string(inputs.size()) + " inputs and " +
               std::to_string(states.size()) + " states";
    }
    return false;
  }
  if (nominal.NumInputs() != kStateDim + kInputDim ||
      nominal.NumOutputs() != kStateDim) {
    if (error) {
      *error = "nominal model must map 6 inputs to 4 outputs, has " +
               std::to_string(nominal.NumInputs()) + " -> " +
               std::to_string(nominal.NumOutputs());
    }
    return false;
  }
  if (window < 0) {
    if (error) *error = "window must be >= 0, got " + std::to_string(window);
    return false;
  }
  const int first = window > 0 && window < t_total ? t_total - window : 0;
  const int m = t_total - first;
  data->inputs.resize(m, kStateDim + kInputDim);
  data->targets.resize(m, kStateDim);
  for (int t = first; t < t_total; ++t) {
    double xu[kStateDim + kInputDim], next[kStateDim];
    for (int i = 0; i < kStateDim; ++i) xu[i] = states[t](i);
    for (int i = 0; i < kInputDim; ++i) xu[kStateDim + i] = inputs[t](i);
    if (!Finite(xu, 6) || !Finite(states[t + 1].data(), kStateDim)) {
      if (error)
        *error = "non-finite state or input at t = " + std::to_string(t);
      return false;
    }
    if (!nominal.Evaluate(xu, next, nullptr) || !Finite(next, kStateDim)) {
      if (error) {
        *error = "nominal model failed at t = " + std::to_string(t);
      }
      return false;
    }
    const int r = t - first;
    for (int i = 0; i < 6; ++i) data->inputs(r, i) = xu[i];
    for (int i = 0; i < kStateDim; ++i) {
      data->targets(r, i) = states[t + 1](i) - next[i];
    }
    data->targets(r, kPhi) = WrapAngle(data->targets(r, kPhi));
  }
  return true;
}

bool BuildObstacleDataset(const std::vector<ObstacleState>& states,
                          ObstacleTarget target, int window, GpDataset* data,
                          std::string* error) {
  const int t_total = static_cast<int>(states.size()) - 1;
  if (t_total < 1) {
    if (error) {
      *error = "obstacle dataset needs >= 2 states, got " +
               std::to_string(states.size());
    }
    return false;
  }
  if (window < 0) {
    if (error) *error = "window must be >= 0, got " + std::to_string(window);
    return false;
  }
  const int first = window > 0 && window < t_total ? t_total - window : 0;
  const int m = t_total - first;
  data->inputs.resize(m, kObstacleDim);
  data->targets.resize(m, kObstacleDim);
  for (int t = first; t < t_total; ++t) {
    if (!Finite(states[t].data(), kObstacleDim) ||
        !Finite(states[t + 1].data(), kObstacleDim)) {
      if (error)
        *error = "non-finite obstacle state at t = " + std::to_string(t);
      return false;
    }
    const int r = t - first;
    data->inputs.row(r) = states[t].transpose();
    if (target == ObstacleTarget::kIncrement) {
      data->targets.row(r) = (states[t + 1] - states[t]).transpose();
      data->targets(r, kPhi) = WrapAngle(data->targets(r, kPhi));
    } else {
      data->targets.row(r) = states[t + 1].transpose();
    }
  }
  return true;
}

}  // namespace riskmpc
