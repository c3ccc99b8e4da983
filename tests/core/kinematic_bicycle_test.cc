#include "riskmpc/core/kinematic_bicycle.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

namespace riskmpc {
namespace {

TEST(KinematicBicycle, DrivesAStraightLineAtConstantSpeed) {
  KinematicBicycleModel f;
  double xu[6] = {1.0, 2.0, 0.3, 5.0, 0.0, 0.0};
  double next[4];
  for (int t = 0; t < 100; ++t) {
    f.Evaluate(xu, next, nullptr);
    for (int i = 0; i < 4; ++i) xu[i] = next[i];
  }
  // 100 steps of 0.1 s at 5 m/s: 50 m along heading 0.3.
  EXPECT_NEAR(xu[0], 1.0 + 50.0 * std::cos(0.3), 1e-9);
  EXPECT_NEAR(xu[1], 2.0 + 50.0 * std::sin(0.3), 1e-9);
  EXPECT_NEAR(xu[2], 0.3, 1e-12);
  EXPECT_NEAR(xu[3], 5.0, 1e-12);
}

TEST(KinematicBicycle, AcceleratesLinearly) {
  KinematicBicycleModel f;
  double xu[6] = {0.0, 0.0, 0.0, 2.0, 1.5, 0.0};
  double next[4];
  f.Evaluate(xu, next, nullptr);
  EXPECT_NEAR(next[3], 2.0 + 0.1 * 1.5, 1e-12);
}

TEST(KinematicBicycle, SteadySteeringDrivesTheClosedFormCircle) {
  const double delta = 0.2, v = 4.0;
  KinematicBicycleParams p;
  p.ts = 1e-4;  // fine steps, so the polygon approaches the circle
  KinematicBicycleModel f(p);
  const double radius = KinematicTurnRadius(delta, p.length);
  // Yaw rate v / R: after one full period the car is back where it started;
  // every point lies on the circle of radius R (the rear-to-cg geometry puts
  // the velocity at angle beta, the radius is the same for every step).
  double xu[6] = {0.0, 0.0, 0.0, v, 0.0, delta};
  double next[4];
  const double beta = std::atan(0.5 * std::tan(delta));
  // The centre is perpendicular to the velocity direction phi + beta.
  const double cx = -radius * std::sin(beta);
  const double cy = radius * std::cos(beta);
  const int steps = static_cast<int>(2.0 * M_PI * radius / (v * p.ts));
  double max_err = 0.0;
  for (int t = 0; t < steps; ++t) {
    f.Evaluate(xu, next, nullptr);
    for (int i = 0; i < 4; ++i) xu[i] = next[i];
    max_err = std::max(max_err,
                       std::abs(std::hypot(xu[0] - cx, xu[1] - cy) - radius));
  }
  EXPECT_LT(max_err, 1e-3 * radius);
  EXPECT_NEAR(xu[2], 2.0 * M_PI, 2.0 * v * p.ts / radius);
}

TEST(KinematicBicycle, AnalyticJacobianMatchesAutoDiff) {
  KinematicBicycleModel analytic;
  AutoDiffModel<KinematicBicycle, 4, 6> autodiff(KinematicBicycle{});
  const double points[3][6] = {{1.0, -2.0, 0.7, 4.0, 0.5, 0.3},
                               {0.0, 0.0, -2.5, 0.0, -1.0, -1.1},
                               {10.0, 3.0, 3.0, 12.0, 3.0, 0.01}};
  for (const auto& xu : points) {
    double y1[4], y2[4], j1[24], j2[24];
    analytic.Evaluate(xu, y1, j1);
    autodiff.Evaluate(xu, y2, j2);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(y1[i], y2[i], 1e-14);
    for (int i = 0; i < 24; ++i) EXPECT_NEAR(j1[i], j2[i], 1e-12) << i;
  }
}

// The step with the Jacobian shares its trigonometric values with the
// Jacobian; it must still round as the step without, or the evaluations
// with and without sensitivities would disagree. (Not against the functor
// inlined here: where a compiler fuses the step's multiply-adds depends on
// the code around it.)
TEST(KinematicBicycle, StepWithJacobianIsTheStepWithoutToTheBit) {
  KinematicBicycleModel f;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> pos(-100.0, 100.0), ang(-4.0, 4.0),
      speed(-2.0, 30.0), accel(-6.0, 6.0), steer(-0.7, 0.7);
  for (int i = 0; i < 20000; ++i) {
    const double xu[6] = {pos(rng),   pos(rng),   ang(rng),
                          speed(rng), accel(rng), steer(rng)};
    double with_jacobian[4], alone[4], jac[24];
    ASSERT_TRUE(f.Evaluate(xu, with_jacobian, jac));
    ASSERT_TRUE(f.Evaluate(xu, alone, nullptr));
    ASSERT_EQ(std::memcmp(with_jacobian, alone, sizeof(alone)), 0)
        << "input " << i;
  }
}

TEST(KinematicBicycleParams, RejectsNonPositiveLengthWithAMessage) {
  KinematicBicycleParams p;
  p.length = -1.0;
  std::string error;
  EXPECT_FALSE(p.IsValid(&error));
  EXPECT_NE(error.find("length"), std::string::npos);
}

}  // namespace
}  // namespace riskmpc
