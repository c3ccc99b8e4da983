#include "riskmpc/core/vehicle_plant.h"

#include <algorithm>
#include <cmath>

namespace riskmpc {
namespace {
constexpr double kGravity = 9.81;
enum { sX, sY, sPsi, sVx, sVy, sR, sA };
}  // namespace

bool VehiclePlantParams::IsValid(std::string* error) const {
  auto fail = [&](const char* field, double value) {
    if (error) {
      *error = std::string("VehiclePlantParams.") + field +
               " must be positive, got " + std::to_string(value);
    }
    return false;
  };
  const std::pair<const char*, double> positive[] = {
      {"mass", mass},
      {"yaw_inertia", yaw_inertia},
      {"lf", lf},
      {"lr", lr},
      {"cornering_front", cornering_front},
      {"cornering_rear", cornering_rear},
      {"friction", friction},
      {"accel_lag", accel_lag},
      {"max_steer", max_steer},
      {"max_accel", max_accel},
      {"substep", substep},
      {"length", length},
      {"width", width}};
  for (const auto& [name, v] : positive) {
    if (!(v > 0.0) || !std::isfinite(v)) return fail(name, v);
  }
  if (!(blend_high > blend_low) || blend_low < 0.0) {
    if (error)
      *error = "VehiclePlantParams.blend_high must exceed blend_low >= 0";
    return false;
  }
  return true;
}

VehiclePlant::VehiclePlant(VehiclePlantParams params) : params_(params) {}

void VehiclePlant::Reset(const EgoState& x0) {
  state_.setZero();
  state_[sX] = x0[kX];
  state_[sY] = x0[kY];
  state_[sPsi] = x0[kPhi];
  state_[sVx] = std::max(0.0, x0[kV]);
}

VehiclePlant::FullState VehiclePlant::Derivative(const FullState& s,
                                                 const Input& u) const {
  const VehiclePlantParams& p = params_;
  const double delta = u[kSteer];
  const double vx = s[sVx], vy = s[sVy], r = s[sR], psi = s[sPsi];
  const double wheelbase = p.lf + p.lr;
  const double speed = std::hypot(vx, vy);

  // Longitudinal resistance (smooth sign so that the car rests at v = 0).
  const double resist =
      0.5 * p.air_density * p.drag_area * vx * std::abs(vx) / p.mass +
      p.rolling_resistance * kGravity * std::tanh(vx / 0.2);
  const double a_long = s[sA] - resist;

  FullState dyn = FullState::Zero();
  {
    const double vx_safe = std::max(vx, 0.5);
    const double alpha_f = delta - std::atan2(vy + p.lf * r, vx_safe);
    const double alpha_r = -std::atan2(vy - p.lr * r, vx_safe);
    const double fz_f = p.mass * kGravity * p.lr / wheelbase;
    const double fz_r = p.mass * kGravity * p.lf / wheelbase;
    const double cap_f = p.friction * fz_f, cap_r = p.friction * fz_r;
    const double fy_f = cap_f * std::tanh(p.cornering_front * alpha_f / cap_f);
    const double fy_r = cap_r * std::tanh(p.cornering_rear * alpha_r / cap_r);
    dyn[sVx] = a_long - fy_f * std::sin(delta) / p.mass + vy * r;
    dyn[sVy] = (fy_f * std::cos(delta) + fy_r) / p.mass - vx * r;
    dyn[sR] = (p.lf * fy_f * std::cos(delta) - p.lr * fy_r) / p.yaw_inertia;
  }
  FullState kin = FullState::Zero();
  {
    // Kinematic bicycle with the plant's geometry: the slip angle at the CG
    // is fixed by the steering; lateral velocity and yaw rate relax to it.
    constexpr double kRelax = 0.05;  // [s]
    const double beta = std::atan(p.lr * std::tan(delta) / wheelbase);
    kin[sVx] = a_long * std::cos(beta);
    kin[sVy] = (speed * std::sin(beta) - vy) / kRelax;
    kin[sR] = (speed * std::sin(beta) / p.lr - r) / kRelax;
  }
  const double w = std::clamp(
      (speed - p.blend_low) / (p.blend_high - p.blend_low), 0.0, 1.0);
  FullState d = w * dyn + (1.0 - w) * kin;
  d[sX] = vx * std::cos(psi) - vy * std::sin(psi);
  d[sY] = vx * std::sin(psi) + vy * std::cos(psi);
  d[sPsi] = r;
  d[sA] = (u[kAccel] - s[sA]) / p.accel_lag;
  return d;
}

void VehiclePlant::Step(const Input& u_in, double dt) {
  Input u = u_in;
  if (!u.allFinite()) u = Input(-params_.max_accel, 0.0);
  u[kAccel] = std::clamp(u[kAccel], -params_.max_accel, params_.max_accel);
  u[kSteer] = std::clamp(u[kSteer], -params_.max_steer, params_.max_steer);
  const int n =
      std::max(1, static_cast<int>(std::ceil(dt / params_.substep - 1e-9)));
  const double h = dt / n;
  for (int i = 0; i < n; ++i) {
    const FullState k1 = Derivative(state_, u);
    const FullState k2 = Derivative(state_ + 0.5 * h * k1, u);
    const FullState k3 = Derivative(state_ + 0.5 * h * k2, u);
    const FullState k4 = Derivative(state_ + h * k3, u);
    state_ += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    // No reversing: braking stops the car.
    if (state_[sVx] < 0.0) {
      state_[sVx] = 0.0;
      state_[sVy] = 0.0;
      state_[sR] = 0.0;
      state_[sA] = std::max(state_[sA], 0.0);
    }
  }
}

EgoState VehiclePlant::Observe() const {
  return EgoState(state_[sX], state_[sY], state_[sPsi],
                  std::hypot(state_[sVx], state_[sVy]));
}

}  // namespace riskmpc
