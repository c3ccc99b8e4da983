#include "riskmpc/core/kinematic_bicycle.h"

#include <cmath>

namespace riskmpc {

bool KinematicBicycleParams::IsValid(std::string* error) const {
  if (!(ts > 0.0) || !std::isfinite(ts)) {
    if (error)
      *error =
          "KinematicBicycleParams.ts must be > 0, got " + std::to_string(ts);
    return false;
  }
  if (!(length > 0.0) || !std::isfinite(length)) {
    if (error)
      *error = "KinematicBicycleParams.length must be > 0, got " +
               std::to_string(length);
    return false;
  }
  return true;
}

namespace {

// Out of line on purpose: inlined into Evaluate, GCC merged the step's
// arithmetic with the Jacobian's and fused its multiply-adds differently,
// and the step no longer rounded as the step alone does, on which every
// published closed loop was computed (scripts/check_published.py).
#if defined(__GNUC__)
__attribute__((noinline))
#endif
void StepFrom(const KinematicBicycle& model, const double* xu, double t,
              double c, double s, double cb, double* next) {
  model.Advance(xu, xu + kStateDim, t, c, s, cb, next);
}

}  // namespace

bool KinematicBicycleModel::Evaluate(const double* xu, double* next,
                                     double* jacobian) const {
  if (jacobian == nullptr) return model_(xu, next);
  const double ts = model_.params.ts;
  const double len = model_.params.length;
  const double phi = xu[kPhi], v = xu[kV], delta = xu[kStateDim + kSteer];
  // The functor's trigonometric values, each computed once for the step
  // and its Jacobian (they were half of an evaluation's time).
  const double t = std::tan(delta);
  const double beta = std::atan(0.5 * t);
  const double c = std::cos(phi + beta), s = std::sin(phi + beta);
  const double cb = std::cos(beta), sb = std::sin(beta);
  StepFrom(model_, xu, t, c, s, cb, next);
  const double dt_ddelta = 1.0 + t * t;  // sec^2
  const double dbeta_ddelta = 0.5 * dt_ddelta / (1.0 + 0.25 * t * t);
  Eigen::Map<Eigen::Matrix<double, 4, 6, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  J(0, 0) = 1.0;
  J(0, 2) = -ts * v * s;
  J(0, 3) = ts * c;
  J(0, 5) = -ts * v * s * dbeta_ddelta;
  J(1, 1) = 1.0;
  J(1, 2) = ts * v * c;
  J(1, 3) = ts * s;
  J(1, 5) = ts * v * c * dbeta_ddelta;
  J(2, 2) = 1.0;
  J(2, 3) = ts * t * cb / len;
  J(2, 5) = ts * v / len * (dt_ddelta * cb - t * sb * dbeta_ddelta);
  J(3, 3) = 1.0;
  J(3, 4) = ts;
  return true;
}

double KinematicTurnRadius(double delta, double length) {
  const double beta = std::atan(0.5 * std::tan(delta));
  return length / (std::tan(delta) * std::cos(beta));
}

}  // namespace riskmpc
