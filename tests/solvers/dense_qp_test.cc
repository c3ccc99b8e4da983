// The interior-point QP of the sqp solver against closed forms and the KKT
// conditions, which identify the optimum of a strictly convex QP.
#include "dense_qp.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <limits>
#include <string>

#include "allocation_counter.h"
#include "qp_instance.h"

namespace riskmpc {
namespace internal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(DenseQp, SolvesAnUnconstrainedQpInClosedForm) {
  const Eigen::MatrixXd H = RandomSpd(6, 1);
  const Eigen::VectorXd g = Eigen::VectorXd::LinSpaced(6, -1.0, 2.0);
  DenseQp qp;
  const DenseQp::Result r =
      qp.Solve(H, g, RowMajorMatrix(0, 6), Eigen::VectorXd(0),
               Eigen::VectorXd::Constant(6, -kInf),
               Eigen::VectorXd::Constant(6, kInf), 1e4);
  ASSERT_TRUE(r.ok) << r.message;
  const Eigen::VectorXd expected = -H.llt().solve(g);
  EXPECT_LT((qp.x() - expected).lpNorm<Eigen::Infinity>(), 1e-8);
}

TEST(DenseQp, ClampsTheMinimiserOfASeparableQpToTheBox) {
  const Eigen::VectorXd h = Eigen::VectorXd::LinSpaced(5, 1.0, 3.0);
  const Eigen::VectorXd g(Eigen::VectorXd::LinSpaced(5, -4.0, 4.0));
  Eigen::VectorXd lo(5), hi(5);
  lo << -1.0, -kInf, -0.5, 0.0, -2.0;
  hi << 1.0, 0.5, kInf, 0.0, -1.5;
  DenseQp qp;
  const DenseQp::Result r =
      qp.Solve(Eigen::MatrixXd(h.asDiagonal()), g, RowMajorMatrix(0, 5),
               Eigen::VectorXd(0), lo, hi, 1e4);
  ASSERT_TRUE(r.ok) << r.message;
  for (int i = 0; i < 5; ++i) {
    const double expected = std::min(std::max(-g[i] / h[i], lo[i]), hi[i]);
    EXPECT_NEAR(qp.x()[i], expected, 1e-8) << i;
  }
}

// min 1/2 ||x - p||^2 s.t. a^T x <= b: x* = p - lambda a with
// lambda = max(0, (a^T p - b) / ||a||^2).
TEST(DenseQp, FindsTheProjectionOntoAHalfSpaceAndItsMultiplier) {
  Eigen::VectorXd p(3), a(3);
  p << 2.0, -1.0, 0.5;
  a << 1.0, 2.0, -1.0;
  for (double b : {-3.0, 5.0}) {
    RowMajorMatrix A(1, 3);
    A.row(0) = a.transpose();
    DenseQp qp;
    const DenseQp::Result r = qp.Solve(Eigen::MatrixXd::Identity(3, 3), -p, A,
                                       Eigen::VectorXd::Constant(1, b),
                                       Eigen::VectorXd::Constant(3, -kInf),
                                       Eigen::VectorXd::Constant(3, kInf), 1e4);
    ASSERT_TRUE(r.ok) << r.message;
    const double lambda = std::max(0.0, (a.dot(p) - b) / a.squaredNorm());
    EXPECT_LT((qp.x() - (p - lambda * a)).lpNorm<Eigen::Infinity>(), 1e-8);
    EXPECT_NEAR(qp.multipliers()[0], lambda, 1e-7);
    EXPECT_NEAR(qp.slacks()[0], 0.0, 1e-8);
  }
}

TEST(DenseQp, MeetsTheKktConditionsOfARandomQpWithBoxAndConstraints) {
  const int n = 12, m = 20;
  const Eigen::MatrixXd H = RandomSpd(n, 7);
  std::srand(11);
  const Eigen::VectorXd g = 3.0 * Eigen::VectorXd::Random(n);
  RowMajorMatrix A = Eigen::MatrixXd::Random(m, n);
  // b > 0 keeps x = 0 strictly feasible, so no elastic slack is needed.
  const Eigen::VectorXd b = 0.2 + Eigen::VectorXd::Random(m).array().abs();
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(n, -0.3);
  const Eigen::VectorXd hi = Eigen::VectorXd::Constant(n, 0.4);
  DenseQp qp;
  const DenseQp::Result r = qp.Solve(H, g, A, b, lo, hi, 1e4);
  ASSERT_TRUE(r.ok) << r.message;
  const Eigen::VectorXd& x = qp.x();
  const Eigen::VectorXd& y = qp.multipliers();
  EXPECT_LE((A * x - b).maxCoeff(), 1e-8);
  EXPECT_GE(y.minCoeff(), -1e-12);
  EXPECT_LT(qp.slacks().lpNorm<Eigen::Infinity>(), 1e-8);
  for (int i = 0; i < m; ++i) {
    EXPECT_LT(std::min(y[i], b[i] - A.row(i).dot(x)), 1e-7) << i;
  }
  // Stationarity up to the bound multipliers: a free variable has zero
  // gradient, one at a bound a gradient pointing out of the box.
  const Eigen::VectorXd grad = H * x + g + A.transpose() * y;
  int active = 0;
  for (int i = 0; i < n; ++i) {
    if (x[i] <= lo[i] + 1e-7) {
      EXPECT_GE(grad[i], -1e-7) << i;
      ++active;
    } else if (x[i] >= hi[i] - 1e-7) {
      EXPECT_LE(grad[i], 1e-7) << i;
      ++active;
    } else {
      EXPECT_NEAR(grad[i], 0.0, 1e-7) << i;
    }
  }
  EXPECT_GT(active + (y.array() > 1e-6).count(), 0);  // not a trivial case
}

// A QP of the sqp solver's first step on the benchmark's DR-UT instance.
// Full Mehrotra steps cycled here: two steering variables jumped between
// their bounds every other iteration until the 60-iteration cap.
TEST(DenseQp, ConvergesOnAnMpcStepWhereFullStepsCycled) {
  QpInstance p;
  ASSERT_TRUE(
      LoadQp(std::string(RISKMPC_TEST_DATA_DIR) + "/sqp_cycling_qp.txt", &p));
  DenseQp qp;
  const DenseQp::Result r = qp.Solve(p.H, p.g, p.A, p.b, p.lo, p.hi, p.w);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_STREQ(r.message, "dense QP: converged");
  EXPECT_LT(r.iterations, 40);
  const Eigen::VectorXd& x = qp.x();
  const Eigen::VectorXd& y = qp.multipliers();
  const Eigen::VectorXd& sl = qp.slacks();
  const double scale = 1.0 + p.g.lpNorm<Eigen::Infinity>();
  EXPECT_LE((p.A * x - sl - p.b).maxCoeff(), 1e-8);
  EXPECT_GE(y.minCoeff(), -1e-9);
  EXPECT_LE(y.maxCoeff(), p.w + 1e-6);
  for (int i = 0; i < p.b.size(); ++i) {
    EXPECT_LT(y[i] * (p.b[i] - p.A.row(i).dot(x) + sl[i]), 1e-8 * scale) << i;
    EXPECT_LT((p.w - y[i]) * sl[i], 1e-8 * scale) << i;
  }
  const Eigen::VectorXd grad = p.H * x + p.g + p.A.transpose() * y;
  for (int i = 0; i < p.g.size(); ++i) {
    if (x[i] <= p.lo[i] + 1e-7) {
      EXPECT_GE(grad[i], -1e-6 * scale) << i;
    } else if (x[i] >= p.hi[i] - 1e-7) {
      EXPECT_LE(grad[i], 1e-6 * scale) << i;
    } else {
      EXPECT_NEAR(grad[i], 0.0, 1e-6 * scale) << i;
    }
  }
}

// x <= -1 and x >= 1 cannot both hold: the elastic QP minimises
// 1/2 x^2 + w (s1 + s2), whose minimiser is x = 0 with s1 = s2 = 1.
TEST(DenseQp, MinimisesTheL1ViolationOfInconsistentConstraints) {
  RowMajorMatrix A(2, 1);
  A << 1.0, -1.0;
  const Eigen::VectorXd b = Eigen::VectorXd::Constant(2, -1.0);
  DenseQp qp;
  const DenseQp::Result r =
      qp.Solve(Eigen::MatrixXd::Identity(1, 1), Eigen::VectorXd::Zero(1), A, b,
               Eigen::VectorXd::Constant(1, -kInf),
               Eigen::VectorXd::Constant(1, kInf), 100.0);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_NEAR(qp.x()[0], 0.0, 1e-7);
  EXPECT_NEAR(qp.slacks()[0], 1.0, 1e-7);
  EXPECT_NEAR(qp.slacks()[1], 1.0, 1e-7);
}

// The sqp solver calls the QP several times per control step; once its
// buffers have their sizes, a solve (to convergence, or ending at the
// iteration cap with its best iterate) allocates nothing. The first solve,
// which sizes them, does.
TEST(DenseQp, AllocatesNothingOnceItsBuffersHaveTheirSizes) {
  RISKMPC_SKIP_UNLESS_ALLOCATIONS_COUNTED();
  const int n = 12, m = 20;
  std::srand(3);
  RowMajorMatrix A = Eigen::MatrixXd::Random(m, n);
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(n, -0.3);
  const Eigen::VectorXd hi = Eigen::VectorXd::Constant(n, 0.4);
  DenseQp qp;
  for (int round = 0; round < 3; ++round) {
    const Eigen::MatrixXd H = RandomSpd(n, 20 + round);
    const Eigen::VectorXd g = 3.0 * Eigen::VectorXd::Random(n);
    // Some constraints violated at x = 0: the elastic slacks are used.
    const Eigen::VectorXd b = Eigen::VectorXd::Random(m);
    long allocations;
    DenseQp::Result r;
    {
      testing_support::AllocationCounter counter;
      r = qp.Solve(H, g, A, b, lo, hi, 1e4);
      allocations = counter.count();
    }
    ASSERT_TRUE(r.ok) << r.message;
    if (round == 0) {
      EXPECT_GT(allocations, 0);  // sizing the buffers: the count works
    } else {
      EXPECT_EQ(allocations, 0) << "round " << round;
    }
  }
  DenseQp::Options capped;
  capped.max_iterations = 3;
  capped.acceptable_tolerance = 1e6;  // the best iterate is taken
  DenseQp short_qp(capped);
  const Eigen::MatrixXd H = RandomSpd(n, 30);
  const Eigen::VectorXd g = Eigen::VectorXd::Random(n);
  const Eigen::VectorXd b = Eigen::VectorXd::Random(m);
  short_qp.Solve(H, g, A, b, lo, hi, 1e4);
  testing_support::AllocationCounter counter;
  const DenseQp::Result r = short_qp.Solve(H, g, A, b, lo, hi, 1e4);
  EXPECT_TRUE(r.ok);
  EXPECT_STREQ(r.message,
               "dense QP: iteration cap reached, best iterate accepted");
  EXPECT_EQ(counter.count(), 0);
}

TEST(DenseQp, RejectsInconsistentDimensionsWithAMessage) {
  DenseQp qp;
  const DenseQp::Result r =
      qp.Solve(Eigen::MatrixXd::Identity(2, 2), Eigen::VectorXd::Zero(3),
               RowMajorMatrix(0, 3), Eigen::VectorXd(0),
               Eigen::VectorXd::Zero(3), Eigen::VectorXd::Zero(3), 1.0);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(std::string(r.message).find("dimensions"), std::string::npos);
}

}  // namespace
}  // namespace internal
}  // namespace riskmpc
