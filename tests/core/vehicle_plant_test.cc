#include "riskmpc/core/vehicle_plant.h"

#include <gtest/gtest.h>

#include <cmath>

#include "riskmpc/core/kinematic_bicycle.h"

namespace riskmpc {
namespace {

// Steady-state yaw rate of the plant after `seconds` of constant steering
// (speed held by the commanded acceleration against drag).
double PlantYawRate(const VehiclePlant& proto, double speed, double steer,
                    double seconds) {
  VehiclePlant plant(proto.params());
  plant.Reset(EgoState(0, 0, 0, speed));
  const int n = static_cast<int>(seconds / 0.01);
  for (int i = 0; i < n; ++i) {
    const double a = 1.0 * (speed - plant.Observe()[kV]);
    plant.Step(Input(a, steer), 0.01);
  }
  return plant.state()[5];
}

// Kinematic yaw rate v tan(delta) cos(beta) / L.
double KinematicYawRate(double speed, double steer, double length) {
  const double beta = std::atan(0.5 * std::tan(steer));
  return speed * std::tan(steer) * std::cos(beta) / length;
}

TEST(VehiclePlant, MatchesTheKinematicModelAtLowLateralAcceleration) {
  // 5 m/s at 0.05 rad: about 0.43 m/s^2 lateral. The kinematic bicycle with
  // the plant's own wheelbase (lr / L = 0.499, the nominal model's 1/2)
  // is the low-acceleration limit; understeer and the tyre slip take a few %.
  VehiclePlant plant;
  const double wheelbase = plant.params().lf + plant.params().lr;
  const double r = PlantYawRate(plant, 5.0, 0.05, 3.0);
  EXPECT_NEAR(r / KinematicYawRate(5.0, 0.05, wheelbase), 1.0, 0.05);
}

TEST(VehiclePlant, DepartsFromTheKinematicModelAtHighLateralAcceleration) {
  // 15 m/s at 0.3 rad asks for about 70 m/s^2: the tyres saturate near
  // mu g = 8.8 m/s^2, so the yaw rate stays far below the kinematic one.
  VehiclePlant plant;
  const double wheelbase = plant.params().lf + plant.params().lr;
  const double r = PlantYawRate(plant, 15.0, 0.3, 2.0);
  EXPECT_LT(r / KinematicYawRate(15.0, 0.3, wheelbase), 0.5);
  EXPECT_LT(std::abs(r) * 15.0, 1.1 * plant.params().friction * 9.81);
}

TEST(VehiclePlant, DiffersFromTheNominalModelItIsControlledWith) {
  // The nominal L = 4.611 m against the plant's 2.875 m wheelbase: in a
  // steady turn the plant yaws about 1.6 times faster, the mismatch the
  // learned residual has to capture.
  VehiclePlant plant;
  const double r = PlantYawRate(plant, 5.0, 0.1, 3.0);
  EXPECT_GT(r / KinematicYawRate(5.0, 0.1, 4.611), 1.4);
}

TEST(VehiclePlant,
     FollowsAccelerationWithAFirstOrderLagAndStopsWithoutReversing) {
  VehiclePlant plant;
  plant.Reset(EgoState(0, 0, 0, 2.0));
  plant.Step(Input(-3.0, 0.0), 0.1);
  // After one lag-constant fraction the realised deceleration is partial.
  const double v1 = plant.Observe()[kV];
  EXPECT_GT(v1, 2.0 - 0.3);
  EXPECT_LT(v1, 2.0);
  for (int i = 0; i < 50; ++i) plant.Step(Input(-3.0, 0.0), 0.1);
  EXPECT_GE(plant.Observe()[kV], 0.0);
  EXPECT_LT(plant.Observe()[kV], 1e-9);
}

TEST(VehiclePlant, ReplacesNonFiniteCommandsByBraking) {
  VehiclePlant plant;
  plant.Reset(EgoState(0, 0, 0, 5.0));
  plant.Step(Input(NAN, NAN), 0.5);
  EXPECT_TRUE(plant.Observe().allFinite());
  EXPECT_LT(plant.Observe()[kV], 5.0);
}

TEST(VehiclePlantParams, RejectsANegativeMassByName) {
  VehiclePlantParams p;
  p.mass = -1.0;
  std::string error;
  EXPECT_FALSE(p.IsValid(&error));
  EXPECT_NE(error.find("mass"), std::string::npos);
}

}  // namespace
}  // namespace riskmpc
