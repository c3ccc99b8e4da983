// The true ego plant: a dynamic bicycle that the nominal kinematic model does
// not match, standing in for the vehicle physics of a driving simulator so
// that the learned residual has something real to learn.
//
// State [x, y, psi, vx, vy, r, a] (CG position, yaw, body-frame velocities,
// yaw rate, realised acceleration). Features the kinematic model ignores:
// tyre slip with saturating cornering forces F = mu Fz tanh(C alpha / (mu
// Fz)), mass and yaw inertia, a wheelbase of 2.875 m (not 4.611 m), a
// first-order acceleration lag, aerodynamic drag and rolling resistance, and
// a blend to kinematic behaviour at low speed (the dynamic model is singular
// at v = 0). Integrated with RK4 substeps; no reversing.
//
//   riskmpc::VehiclePlant plant;
//   plant.Reset(riskmpc::EgoState(1.75, 0.0, M_PI / 2, 5.0));
//   plant.Step(riskmpc::Input(0.5, 0.02), 0.1);
//   riskmpc::EgoState x = plant.Observe();   // [x, y, psi, speed]
#ifndef RISKMPC_CORE_VEHICLE_PLANT_H_
#define RISKMPC_CORE_VEHICLE_PLANT_H_

#include <Eigen/Core>
#include <string>

#include "riskmpc/core/types.h"

namespace riskmpc {

// Defaults: a mid-size sedan of the class the paper's simulator drove (a
// Tesla Model 3: 1611 kg, 2.875 m wheelbase, 4.69 m x 1.85 m); tyre
// stiffness, inertia and resistance coefficients are textbook values for
// such a car (Rajamani, Vehicle Dynamics and Control, ch. 2 and 4).
struct VehiclePlantParams {
  double mass = 1611.0;              // [kg]
  double yaw_inertia = 2600.0;       // [kg m^2]
  double lf = 1.44;                  // CG to front axle [m]
  double lr = 1.435;                 // CG to rear axle [m]
  double cornering_front = 90000.0;  // [N/rad] per axle
  double cornering_rear = 110000.0;  // [N/rad] per axle (understeer)
  double friction = 0.9;             // tyre-road friction coefficient
  double drag_area = 0.51;           // Cd * A [m^2]
  double air_density = 1.2;          // [kg/m^3]
  double rolling_resistance = 0.012;
  double accel_lag = 0.25;  // first-order lag of acceleration [s]
  double max_steer = 1.22;  // actuator limit [rad]
  double max_accel = 3.0;   // actuator limit [m/s^2]
  double blend_low = 1.0;   // below this speed: kinematic [m/s]
  double blend_high = 3.0;  // above this speed: dynamic [m/s]
  double substep = 0.01;    // RK4 step [s]
  double length = 4.69;     // body [m]
  double width = 1.85;      // body [m]
  bool IsValid(std::string* error) const;
};

class VehiclePlant {
 public:
  using FullState = Eigen::Matrix<double, 7, 1>;
  explicit VehiclePlant(VehiclePlantParams params = VehiclePlantParams());

  // Starts at [x, y, psi, v] driving straight, realised acceleration zero.
  void Reset(const EgoState& x0);
  // Applies u for dt seconds. Commands are clamped to the actuator limits;
  // non-finite commands are replaced by full braking and no steering.
  void Step(const Input& u, double dt);
  // [x, y, psi, speed].
  EgoState Observe() const;
  const FullState& state() const { return state_; }
  const VehiclePlantParams& params() const { return params_; }

  // Time derivative of the full state (exposed for tests).
  FullState Derivative(const FullState& s, const Input& u) const;

 private:
  VehiclePlantParams params_;
  FullState state_ = FullState::Zero();
};

}  // namespace riskmpc

#endif  // RISKMPC_CORE_VEHICLE_PLANT_H_
