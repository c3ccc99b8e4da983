// The dual active-set QP of the sqp solver against closed forms, the KKT
// conditions (which identify the optimum of a strictly convex QP) and the
// interior-point QP.
#include "dual_active_set_qp.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "allocation_counter.h"
#include "dense_qp.h"
#include "qp_instance.h"

namespace riskmpc {
namespace internal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
using Status = DualActiveSetQp::Status;

double Objective(const QpInstance& p, const Eigen::VectorXd& x) {
  return 0.5 * x.dot(p.H * x) + p.g.dot(x);
}

// The KKT conditions with the bound multipliers eliminated: feasible, y >=
// 0 and complementary, and the gradient of the Lagrangian zero at a free
// variable and pointing out of the box at one on a bound. Each to tol
// relative to the size of its terms, so that large multipliers are judged
// as they are computed.
void ExpectKkt(const QpInstance& p, const Eigen::VectorXd& x,
               const Eigen::VectorXd& y, double tol) {
  const double x_size = x.lpNorm<Eigen::Infinity>();
  const Eigen::VectorXd aty = p.A.transpose() * y;
  const Eigen::VectorXd grad = p.H * x + p.g + aty;
  const double scale = 1.0 + p.g.lpNorm<Eigen::Infinity>() +
                       (p.H * x).lpNorm<Eigen::Infinity>() +
                       (y.size() > 0 ? aty.lpNorm<Eigen::Infinity>() : 0.0);
  if (p.b.size() > 0) {
    EXPECT_GE(y.minCoeff(), 0.0);
  }
  for (int i = 0; i < p.b.size(); ++i) {
    const double size = 1.0 + std::abs(p.b[i]) + p.A.row(i).norm() * x_size;
    const double slack = p.b[i] - p.A.row(i).dot(x);
    EXPECT_GE(slack, -tol * size) << i;  // feasible
    if (y[i] > 0.0) {
      EXPECT_LT(std::abs(slack), tol * size) << i;
    }
  }
  for (int i = 0; i < p.g.size(); ++i) {
    const double size = 1.0 + x_size;
    EXPECT_GE(x[i], p.lo[i] - tol * size) << i;
    EXPECT_LE(x[i], p.hi[i] + tol * size) << i;
    const bool at_lower = x[i] <= p.lo[i] + tol * size;
    const bool at_upper = x[i] >= p.hi[i] - tol * size;
    if (at_lower && at_upper) continue;  // fixed: either sign
    if (at_lower) {
      EXPECT_GE(grad[i], -tol * scale) << i;
    } else if (at_upper) {
      EXPECT_LE(grad[i], tol * scale) << i;
    } else {
      EXPECT_NEAR(grad[i], 0.0, tol * scale) << i;
    }
  }
}

QpInstance Unbounded(const Eigen::MatrixXd& H, const Eigen::VectorXd& g) {
  QpInstance p;
  p.H = H;
  p.g = g;
  p.A = RowMajorMatrix(0, g.size());
  p.b.resize(0);
  p.lo = Eigen::VectorXd::Constant(g.size(), -kInf);
  p.hi = Eigen::VectorXd::Constant(g.size(), kInf);
  return p;
}

// A QP of the sqp solver in closed loop (tests/data/sqp_active_set_qp.txt).
bool LoadMpcStepQp(QpInstance* p) {
  return LoadQp(std::string(RISKMPC_TEST_DATA_DIR) + "/sqp_active_set_qp.txt",
                p);
}

DualActiveSetQp::Result Solve(DualActiveSetQp* qp, const QpInstance& p) {
  return qp->Solve(p.H, p.g, p.A, p.b, p.lo, p.hi);
}

TEST(DualActiveSetQp, SolvesAnUnconstrainedQpInClosedForm) {
  const QpInstance p =
      Unbounded(RandomSpd(6, 1), Eigen::VectorXd::LinSpaced(6, -1.0, 2.0));
  DualActiveSetQp qp;
  const DualActiveSetQp::Result r = Solve(&qp, p);
  ASSERT_EQ(r.status, Status::kSolved) << r.message;
  EXPECT_EQ(r.changes, 0);
  const Eigen::VectorXd expected = -p.H.llt().solve(p.g);
  EXPECT_LT((qp.x() - expected).lpNorm<Eigen::Infinity>(), 1e-12);
}

// A diagonal H separates the QP: each x_i is its own minimiser -g_i / h_i
// clamped to [lo_i, hi_i].
TEST(DualActiveSetQp, ClampsTheMinimiserOfASeparableQpToTheBox) {
  QpInstance p = Unbounded(Eigen::Vector4d(1.0, 2.0, 4.0, 0.5).asDiagonal(),
                           Eigen::Vector4d(-3.0, 1.0, 0.2, -0.1));
  p.lo = Eigen::Vector4d(-1.0, -0.25, -kInf, 0.3);
  p.hi = Eigen::Vector4d(2.0, kInf, 1.0, 0.3);  // x_3 fixed
  DualActiveSetQp qp;
  const DualActiveSetQp::Result r = Solve(&qp, p);
  ASSERT_EQ(r.status, Status::kSolved) << r.message;
  EXPECT_NEAR(qp.x()[0], 2.0, 1e-14);    // 3 clamped to 2
  EXPECT_NEAR(qp.x()[1], -0.25, 1e-14);  // -0.5 clamped to -0.25
  EXPECT_NEAR(qp.x()[2], -0.05, 1e-14);  // inside
  EXPECT_NEAR(qp.x()[3], 0.3, 1e-14);    // fixed
}

// min 1/2 ||x - x0||^2 s.t. a^T x <= b from outside: x = x0 - y a with y =
// (a^T x0 - b) / ||a||^2, the multiplier.
TEST(DualActiveSetQp, FindsTheProjectionOntoAHalfSpaceAndItsMultiplier) {
  const Eigen::Vector3d x0(1.0, 2.0, -1.0), a(1.0, -2.0, 2.0);
  QpInstance p = Unbounded(Eigen::Matrix3d::Identity(), -x0);
  p.A = a.transpose();
  p.b = Eigen::VectorXd::Constant(1, -8.0);  // a^T x0 = -5
  DualActiveSetQp qp;
  const DualActiveSetQp::Result r = Solve(&qp, p);
  ASSERT_EQ(r.status, Status::kSolved) << r.message;
  const double y = (a.dot(x0) + 8.0) / a.squaredNorm();
  EXPECT_NEAR(qp.multipliers()[0], y, 1e-14);
  EXPECT_LT((qp.x() - (x0 - y * a)).lpNorm<Eigen::Infinity>(), 1e-14);
}

// x_1 >= 1 twice and x_1 + x_2 >= 1, at min 1/2 ||x||^2: all three are
// active at x = (1, 0), the first two are the same constraint, and the
// multipliers of the two sum to 1 while the third's is 0.
TEST(DualActiveSetQp, SolvesWithLinearlyDependentActiveConstraints) {
  QpInstance p =
      Unbounded(Eigen::Matrix2d::Identity(), Eigen::Vector2d::Zero());
  p.A.resize(3, 2);
  p.A << -1.0, 0.0, -1.0, 0.0, -1.0, -1.0;
  p.b = Eigen::Vector3d(-1.0, -1.0, -1.0);
  DualActiveSetQp qp;
  const DualActiveSetQp::Result r = Solve(&qp, p);
  ASSERT_EQ(r.status, Status::kSolved) << r.message;
  EXPECT_NEAR(qp.x()[0], 1.0, 1e-14);
  EXPECT_NEAR(qp.x()[1], 0.0, 1e-14);
  const Eigen::VectorXd& y = qp.multipliers();
  EXPECT_NEAR(y[0] + y[1], 1.0, 1e-14);
  EXPECT_NEAR(y[2], 0.0, 1e-14);
}

TEST(DualActiveSetQp, ReportsInconsistentConstraintsAsInfeasible) {
  QpInstance p =
      Unbounded(Eigen::MatrixXd::Identity(1, 1), Eigen::VectorXd::Zero(1));
  p.A.resize(2, 1);
  p.A << 1.0, -1.0;  // x <= -1 and x >= 1
  p.b = Eigen::Vector2d(-1.0, -1.0);
  DualActiveSetQp qp;
  const DualActiveSetQp::Result r = Solve(&qp, p);
  EXPECT_EQ(r.status, Status::kInfeasible);
  EXPECT_NE(std::string(r.message).find("infeasible"), std::string::npos);
  // A row against a bound: x <= -1 with x in [0, 1].
  QpInstance q =
      Unbounded(Eigen::MatrixXd::Identity(1, 1), Eigen::VectorXd::Zero(1));
  q.A = RowMajorMatrix::Constant(1, 1, 1.0);
  q.b = Eigen::VectorXd::Constant(1, -1.0);
  q.lo.setZero();
  q.hi.setOnes();
  EXPECT_EQ(Solve(&qp, q).status, Status::kInfeasible);
}

TEST(DualActiveSetQp, RefusesAnIndefiniteHessian) {
  const QpInstance p = Unbounded(Eigen::Vector2d(1.0, -1.0).asDiagonal(),
                                 Eigen::Vector2d::Ones());
  DualActiveSetQp qp;
  const DualActiveSetQp::Result r = Solve(&qp, p);
  EXPECT_EQ(r.status, Status::kFailed);
  EXPECT_NE(std::string(r.message).find("positive definite"),
            std::string::npos);
}

// Random QPs with a box and constraints that a known point satisfies, some
// of them violated at the unconstrained minimiser: the KKT conditions hold
// to round-off, and the interior-point QP finds the same point to its
// tolerance, at no lower objective.
TEST(DualActiveSetQp, MeetsTheKktConditionsAndAgreesWithTheInteriorPointQp) {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const int n = 8 + static_cast<int>(seed % 5) * 4, m = 2 * n;
    QpInstance p;
    p.H = RandomSpd(n, seed);
    std::srand(100 + seed);
    p.g = 5.0 * Eigen::VectorXd::Random(n);
    p.A = Eigen::MatrixXd::Random(m, n);
    p.lo = Eigen::VectorXd::Constant(n, -0.5);
    p.hi = Eigen::VectorXd::Constant(n, 0.6);
    const Eigen::VectorXd feasible = 0.3 * Eigen::VectorXd::Random(n);
    p.b = p.A * feasible + 0.1 * Eigen::VectorXd::Random(m).cwiseAbs();
    DualActiveSetQp qp;
    const DualActiveSetQp::Result r = Solve(&qp, p);
    ASSERT_EQ(r.status, Status::kSolved) << seed << ": " << r.message;
    EXPECT_GT(r.changes, 0) << seed;
    ExpectKkt(p, qp.x(), qp.multipliers(), 1e-10);
    DenseQp ipm;
    ASSERT_TRUE(ipm.Solve(p.H, p.g, p.A, p.b, p.lo, p.hi, 1e4).ok) << seed;
    EXPECT_LT((qp.x() - ipm.x()).lpNorm<Eigen::Infinity>(), 1e-6) << seed;
    EXPECT_LE(
        Objective(p, qp.x()),
        Objective(p, ipm.x()) + 1e-12 * (1.0 + std::abs(Objective(p, ipm.x()))))
        << seed;
  }
}

// A QP of the sqp solver in closed loop, with a few tens of changes of the
// active set. The interior-point QP stops strictly inside, at a higher
// objective; the active-set solution meets the KKT conditions to round-off.
TEST(DualActiveSetQp, SolvesAnMpcStepQpExactly) {
  QpInstance p;
  ASSERT_TRUE(LoadMpcStepQp(&p));
  DualActiveSetQp qp;
  const DualActiveSetQp::Result r = Solve(&qp, p);
  ASSERT_EQ(r.status, Status::kSolved) << r.message;
  EXPECT_GT(r.changes, 20);
  ExpectKkt(p, qp.x(), qp.multipliers(), 1e-9);
  EXPECT_LE(qp.multipliers().maxCoeff(), p.w);  // also the elastic QP's
  DenseQp ipm;
  ASSERT_TRUE(ipm.Solve(p.H, p.g, p.A, p.b, p.lo, p.hi, p.w).ok);
  const double scale = 1.0 + qp.x().lpNorm<Eigen::Infinity>();
  EXPECT_LT((qp.x() - ipm.x()).lpNorm<Eigen::Infinity>(), 1e-4 * scale);
  EXPECT_LE(Objective(p, qp.x()), Objective(p, ipm.x()));
}

// Small random QPs with what degrades an active-set method: duplicated,
// scaled and zero rows, fixed and one-sided bounds, a Hessian with a
// condition number up to 1e6, and constraint sets that may have no
// solution. Every solve ends solved, meeting the KKT conditions to
// round-off, or infeasible, which the elastic interior-point QP confirms by
// finding no point with zero violation; none fails.
TEST(DualActiveSetQp, SolvesOrProvesInfeasibleEveryDegenerateRandomQp) {
  int solved = 0, infeasible = 0;
  for (unsigned seed = 1; seed <= 300; ++seed) {
    const int n = 2 + static_cast<int>(seed % 7);
    const int m = static_cast<int>(seed % 9);
    QpInstance p;
    p.H = RandomSpd(n, seed);
    p.H.diagonal()[0] += std::pow(10.0, static_cast<double>(seed % 7));
    std::srand(1000 + seed);
    p.g = 2.0 * Eigen::VectorXd::Random(n);
    p.A = Eigen::MatrixXd::Random(m, n);
    p.b = Eigen::VectorXd::Random(m);
    for (int r = 1; r < m; ++r) {
      if ((seed + r) % 4 == 0) {  // the row before, scaled
        p.A.row(r) = 1e3 * p.A.row(r - 1);
        p.b[r] = 1e3 * p.b[r - 1];
      }
      if ((seed + r) % 11 == 0) p.A.row(r).setZero();  // 0 <= b_r or not
    }
    p.lo = Eigen::VectorXd::Constant(n, -kInf);
    p.hi = Eigen::VectorXd::Constant(n, kInf);
    for (int j = 0; j < n; ++j) {
      const double c = Eigen::VectorXd::Random(1)[0];
      switch ((seed + j) % 4) {
        case 0:
          p.lo[j] = c - 0.5;
          p.hi[j] = c + 0.5;
          break;
        case 1:
          p.lo[j] = p.hi[j] = c;
          break;  // fixed
        case 2:
          p.hi[j] = c;
          break;
        default:
          break;  // free
      }
    }
    DualActiveSetQp qp;
    const DualActiveSetQp::Result r = Solve(&qp, p);
    ASSERT_NE(r.status, Status::kFailed) << seed << ": " << r.message;
    if (r.status == Status::kSolved) {
      ++solved;
      ASSERT_TRUE(qp.x().allFinite()) << seed;
      ExpectKkt(p, qp.x(), qp.multipliers(), 1e-9);
      continue;
    }
    // An elastic weight far above any multiplier a solution of these
    // would need: a feasible instance would have zero slacks.
    ++infeasible;
    DenseQp elastic;
    ASSERT_TRUE(elastic.Solve(p.H, p.g, p.A, p.b, p.lo, p.hi, 1e6).ok) << seed;
    EXPECT_GT(elastic.slacks().lpNorm<Eigen::Infinity>(), 1e-6) << seed;
  }
  // Both outcomes are exercised.
  EXPECT_GT(solved, 50);
  EXPECT_GT(infeasible, 50);
}

// The warm start of the sqp solver: the active set of one MPC QP as the
// guess for a nearby one (b moved as a step of the receding horizon moves
// it) reaches the cold start's optimum with fewer changes; the exact
// active set as the guess for the same QP, with at most one change per
// active constraint.
TEST(DualActiveSetQp, WarmStartedFromANearbyQpReachesTheSameOptimumSooner) {
  QpInstance p;
  ASSERT_TRUE(LoadMpcStepQp(&p));
  DualActiveSetQp qp;
  const DualActiveSetQp::Result first = Solve(&qp, p);
  ASSERT_EQ(first.status, Status::kSolved) << first.message;
  const std::vector<int> guess = qp.active_set();
  ASSERT_GT(guess.size(), 10u);

  const DualActiveSetQp::Result same =
      qp.Solve(p.H, p.g, p.A, p.b, p.lo, p.hi, guess);
  ASSERT_EQ(same.status, Status::kSolved) << same.message;
  EXPECT_LE(same.changes, static_cast<int>(guess.size()));
  EXPECT_LT(same.changes, first.changes);

  QpInstance nearby = p;
  std::srand(7);
  nearby.b += 0.05 * (1.0 + nearby.b.array().abs())
                         .matrix()
                         .cwiseProduct(Eigen::VectorXd::Random(p.b.size()));
  DualActiveSetQp cold;
  const DualActiveSetQp::Result c = Solve(&cold, nearby);
  ASSERT_EQ(c.status, Status::kSolved) << c.message;
  const DualActiveSetQp::Result w = qp.Solve(
      nearby.H, nearby.g, nearby.A, nearby.b, nearby.lo, nearby.hi, guess);
  ASSERT_EQ(w.status, Status::kSolved) << w.message;
  ExpectKkt(nearby, qp.x(), qp.multipliers(), 1e-9);
  const double scale = 1.0 + cold.x().lpNorm<Eigen::Infinity>();
  EXPECT_LT((qp.x() - cold.x()).lpNorm<Eigen::Infinity>(), 1e-9 * scale);
  EXPECT_LT(w.changes, c.changes);
}

// Any guess changes the path, not the result: all constraints, none,
// random subsets and indices out of range, on random QPs with bounds and
// rows, each solve ends as the cold one does (solved at the same optimum,
// or infeasible).
TEST(DualActiveSetQp, AnyWarmStartGuessLeavesTheOutcomeUnchanged) {
  int solved = 0, infeasible = 0;
  for (unsigned seed = 1; seed <= 100; ++seed) {
    const int n = 3 + static_cast<int>(seed % 6);
    const int m = 2 + static_cast<int>(seed % 7);
    QpInstance p;
    p.H = RandomSpd(n, seed);
    std::srand(2000 + seed);
    p.g = 3.0 * Eigen::VectorXd::Random(n);
    p.A = Eigen::MatrixXd::Random(m, n);
    p.b = 0.5 * Eigen::VectorXd::Random(m);
    p.lo = Eigen::VectorXd::Constant(n, -1.0);
    p.hi = Eigen::VectorXd::Constant(n, 1.0);
    if (seed % 5 == 0) p.hi[0] = p.lo[0];  // a fixed variable
    DualActiveSetQp cold;
    const DualActiveSetQp::Result c = Solve(&cold, p);
    ASSERT_NE(c.status, Status::kFailed) << seed << ": " << c.message;
    const int total = m + 2 * n;
    std::vector<std::vector<int>> guesses(4);
    for (int k = 0; k < total; ++k) guesses[0].push_back(k);  // all
    for (int k = 0; k < total; ++k) {
      if (std::rand() % 2) guesses[1].push_back(k);
      if (std::rand() % 3 == 0) guesses[2].push_back(total - 1 - k);
    }
    guesses[3] = {-1, total, total + 5, 0, 0};  // out of range, repeated
    for (size_t i = 0; i < guesses.size(); ++i) {
      DualActiveSetQp warm;
      const DualActiveSetQp::Result w =
          warm.Solve(p.H, p.g, p.A, p.b, p.lo, p.hi, guesses[i]);
      ASSERT_EQ(w.status, c.status)
          << seed << " guess " << i << ": " << w.message;
      if (w.status != Status::kSolved) continue;
      ExpectKkt(p, warm.x(), warm.multipliers(), 1e-9);
      const double scale = 1.0 + cold.x().lpNorm<Eigen::Infinity>();
      EXPECT_LT((warm.x() - cold.x()).lpNorm<Eigen::Infinity>(), 1e-8 * scale)
          << seed << " guess " << i;
    }
    ++(c.status == Status::kSolved ? solved : infeasible);
  }
  EXPECT_GT(solved, 30);  // both outcomes exercised
  EXPECT_GT(infeasible, 5);
}

// Once the buffers have their sizes, a solve allocates nothing.
TEST(DualActiveSetQp, AllocatesNothingOnceItsBuffersHaveTheirSizes) {
  RISKMPC_SKIP_UNLESS_ALLOCATIONS_COUNTED();
  QpInstance p;
  ASSERT_TRUE(LoadMpcStepQp(&p));
  DualActiveSetQp qp;
  std::vector<int> guess;
  guess.reserve(p.b.size() + 2 * p.g.size());
  for (int round = 0; round < 3; ++round) {
    p.b.array() += 0.01 * round;  // another active set
    long allocations;
    DualActiveSetQp::Result r;
    {
      testing_support::AllocationCounter counter;
      r = Solve(&qp, p);
      // Warm-started from its own active set, as the sqp solver does.
      if (r.status == Status::kSolved) {
        guess = qp.active_set();
        r = qp.Solve(p.H, p.g, p.A, p.b, p.lo, p.hi, guess);
      }
      allocations = counter.count();
    }
    ASSERT_EQ(r.status, Status::kSolved) << r.message;
    if (round == 0) {
      EXPECT_GT(allocations, 0);  // sizing the buffers: the count works
    } else {
      EXPECT_EQ(allocations, 0) << "round " << round;
    }
  }
}

TEST(DualActiveSetQp, RejectsInconsistentDimensionsWithAMessage) {
  DualActiveSetQp qp;
  const DualActiveSetQp::Result r =
      qp.Solve(Eigen::MatrixXd::Identity(2, 2), Eigen::VectorXd::Zero(3),
               RowMajorMatrix(0, 3), Eigen::VectorXd(0),
               Eigen::VectorXd::Zero(3), Eigen::VectorXd::Zero(3));
  EXPECT_EQ(r.status, Status::kFailed);
  EXPECT_NE(std::string(r.message).find("dimensions"), std::string::npos);
}

}  // namespace
}  // namespace internal
}  // namespace riskmpc
