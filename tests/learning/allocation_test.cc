// Predict must not allocate (it runs thousands of times per control step).
// Heap use is counted by tests/support/allocation_counter.h, which sees
// malloc, the allocator of Eigen and of operator new.
#include <gtest/gtest.h>

#include "allocation_counter.h"
#include "riskmpc/learning/gaussian_process.h"
#include "riskmpc/learning/gp_residual_model.h"
#include "riskmpc/learning/gp_transition_model.h"
#include "riskmpc/learning/sparse_gp.h"
#include "test_util.h"

namespace riskmpc {
namespace {

using testing::SmoothData;

// Counts heap allocations made by f.
template <typename F>
long Allocations(F f) {
  testing_support::AllocationCounter counter;
  f();
  return counter.count();
}

TEST(GaussianProcess, PredictPredictBatchAndSlideDoNotAllocate) {
  RISKMPC_SKIP_UNLESS_ALLOCATIONS_COUNTED();
  Matrix x, y;
  SmoothData(80, 6, 4, 51, &x, &y);
  GaussianProcess::Options options;
  options.window_size = 50;
  options.share_hyperparameters = false;
  GaussianProcess gp(options);
  ASSERT_TRUE(
      gp.Fit(x.topRows(50), y.topRows(50),
             std::vector<GpHyperparameters>(4, GpHyperparameters::Default(6)),
             nullptr));
  const Matrix xt = x.transpose(), yt = y.transpose();
  double m[4], v[4], dm[24], dv[24];
  EXPECT_EQ(Allocations([&] { gp.Predict(xt.col(60).data(), m, v, dm, dv); }),
            0);
  // The batch, with outputs of the right size already.
  const Matrix batch = x.bottomRows(30);
  Matrix bm(30, 4), bv(30, 4);
  EXPECT_EQ(Allocations([&] { gp.PredictBatch(batch, &bm, &bv); }), 0);
  // The canary: the counter does see Eigen's allocations.
  EXPECT_GT(Allocations([&] { Matrix big = Matrix::Zero(20, 20); }), 0);
  GpFitReport report;
  report.log_marginal_likelihood.reserve(4);
  EXPECT_EQ(
      Allocations([&] {
        ASSERT_TRUE(gp.Slide(xt.col(60).data(), yt.col(60).data(), &report));
      }),
      0);
}

TEST(GpResidualModel, PredictDoesNotAllocate) {
  RISKMPC_SKIP_UNLESS_ALLOCATIONS_COUNTED();
  Matrix x, y;
  SmoothData(50, 6, 4, 52, &x, &y);
  GpResidualModel model;
  ASSERT_TRUE(model.Fit(GpDataset{x, y}, false, nullptr));
  GpTransitionModel env;
  ASSERT_TRUE(env.Fit(GpDataset{x.leftCols(4), y}, false, nullptr));
  SparseGp sparse;
  ASSERT_TRUE(sparse.Fit(x, y, GpHyperparameters::Default(6), nullptr));
  const double q[6] = {0.1, -0.2, 0.3, 0.4, -0.5, 0.6};
  double m[4], v[4], dm[24], dv[24];
  EXPECT_EQ(Allocations([&] { model.Predict(q, m, v, dm, dv); }), 0);
  EXPECT_EQ(Allocations([&] { env.Predict(q, m, v, dm, dv); }), 0);
  EXPECT_EQ(Allocations([&] { sparse.Predict(q, m, v, dm, dv); }), 0);
}

}  // namespace
}  // namespace riskmpc
