// Counts heap allocations around Propagate: the output is the workspace, so
// a repeated call with unchanged sizes must not allocate.
#include <gtest/gtest.h>

#include <string>

#include "allocation_counter.h"
#include "riskmpc/core/kinematic_bicycle.h"
#include "riskmpc/core/safety_loss.h"
#include "riskmpc/propagation/propagator.h"
#include "test_models.h"

namespace riskmpc {
namespace {

class PropagatorAllocation : public ::testing::TestWithParam<std::string> {};

TEST_P(PropagatorAllocation, RepeatedCallsDoNotAllocate) {
  RISKMPC_SKIP_UNLESS_ALLOCATIONS_COUNTED();
  KinematicBicycleModel f;
  testing_models::RbfSumResidual g = testing_models::MakeBicycleResidual(20);
  testing_models::ConstantVelocityTransition transition;
  SafetyLoss loss(5.0);
  PropagatorOptions options;
  options.mc_particles = 30;
  std::string error;
  auto prop = CreatePropagator(GetParam(), options, &error);
  ASSERT_NE(prop, nullptr) << error;
  PropagationProblem problem;
  problem.nominal = &f;
  problem.residual = &g;
  problem.loss = &loss;
  problem.x0 << 0.0, 0.0, 0.0, 5.0;
  problem.horizon = 10;
  ObstacleForecast fc;
  ASSERT_TRUE(prop->ForecastObstacle(transition, ObstacleState(8, 2, 0, 3), 10,
                                     &fc, &error));
  problem.obstacles = {fc, fc};
  Eigen::MatrixX2d controls = Eigen::MatrixX2d::Constant(10, 2, 0.05);
  Propagation out;
  {
    // The counter sees the first call size the workspace.
    testing_support::AllocationCounter first;
    ASSERT_TRUE(prop->Propagate(problem, controls, true, &out, &error));
    EXPECT_GT(first.count(), 0);
  }
  for (bool sens : {true, false, true}) {
    ASSERT_TRUE(prop->Propagate(problem, controls, sens, &out, &error));
    testing_support::AllocationCounter repeated;
    ASSERT_TRUE(prop->Propagate(problem, controls, sens, &out, &error));
    EXPECT_EQ(repeated.count(), 0) << "with_sensitivities = " << sens;
  }
}

INSTANTIATE_TEST_SUITE_P(Registered, PropagatorAllocation,
                         ::testing::ValuesIn(PropagatorNames()),
                         [](const ::testing::TestParamInfo<std::string>& i) {
                           return i.param;
                         });

}  // namespace
}  // namespace riskmpc
