// Counts heap allocations around Propagate: the output is the workspace, so
// a repeated call with unchanged sizes must not allocate.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <string>

#include "riskmpc/core/kinematic_bicycle.h"
#include "riskmpc/core/safety_loss.h"
#include "riskmpc/propagation/propagator.h"
#include "test_models.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// The replacements pair malloc with free; GCC cannot see that both sides are
// replaced together and warns about a mismatch.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace riskmpc {
namespace {

class PropagatorAllocation : public ::testing::TestWithParam<std::string> {};

TEST_P(PropagatorAllocation, RepeatedCallsDoNotAllocate) {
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
  // The counter sees the first call size the workspace.
  const long start = g_allocations.load();
  ASSERT_TRUE(prop->Propagate(problem, controls, true, &out, &error));
  EXPECT_GT(g_allocations.load() - start, 0);
  for (bool sens : {true, false, true}) {
    ASSERT_TRUE(prop->Propagate(problem, controls, sens, &out, &error));
    const long before = g_allocations.load();
    ASSERT_TRUE(prop->Propagate(problem, controls, sens, &out, &error));
    EXPECT_EQ(g_allocations.load() - before, 0)
        << "with_sensitivities = " << sens;
  }
}

INSTANTIATE_TEST_SUITE_P(Registered, PropagatorAllocation,
                         ::testing::ValuesIn(PropagatorNames()),
                         [](const ::testing::TestParamInfo<std::string>& i) {
                           return i.param;
                         });

}  // namespace
}  // namespace riskmpc
