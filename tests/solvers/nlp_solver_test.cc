#include "riskmpc/solvers/nlp_solver.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace riskmpc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

using RowMajor =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// min 1/2 ||z - p||^2 s.t. ||z||^2 <= 1: z* = p / max(1, ||p||), with the
// multiplier lambda* = max(0, (||p|| - 1) / 2) from z - p + 2 lambda z = 0.
class DiskProjection final : public NlpProblem {
 public:
  explicit DiskProjection(Eigen::VectorXd p) : p_(std::move(p)) {}
  int NumVariables() const override { return p_.size(); }
  int NumResiduals() const override { return p_.size(); }
  int NumConstraints() const override { return 1; }
  void Bounds(double* lower, double* upper) const override {
    std::fill(lower, lower + p_.size(), -kInf);
    std::fill(upper, upper + p_.size(), kInf);
  }
  bool Evaluate(const double* z_ptr, double* r, double* jr, double* c,
                double* jc) const override {
    const int n = p_.size();
    Eigen::Map<const Eigen::VectorXd> z(z_ptr, n);
    if (r) Eigen::Map<Eigen::VectorXd>(r, n) = z - p_;
    if (jr) Eigen::Map<RowMajor>(jr, n, n).setIdentity();
    if (c) c[0] = z.squaredNorm() - 1.0;
    if (jc) Eigen::Map<Eigen::VectorXd>(jc, n) = 2.0 * z;
    return true;
  }

 private:
  Eigen::VectorXd p_;
};

// min 1/2 ||z - p||^2 over a box: the projection of p onto the box.
class BoxProjection final : public NlpProblem {
 public:
  BoxProjection(Eigen::VectorXd p, Eigen::VectorXd lower, Eigen::VectorXd upper,
                double constant_constraint = -1.0, int num_constraints = 0)
      : p_(std::move(p)),
        lower_(std::move(lower)),
        upper_(std::move(upper)),
        constant_constraint_(constant_constraint),
        num_constraints_(num_constraints) {}
  int NumVariables() const override { return p_.size(); }
  int NumResiduals() const override { return p_.size(); }
  int NumConstraints() const override { return num_constraints_; }
  void Bounds(double* lower, double* upper) const override {
    Eigen::Map<Eigen::VectorXd>(lower, p_.size()) = lower_;
    Eigen::Map<Eigen::VectorXd>(upper, p_.size()) = upper_;
  }
  bool Evaluate(const double* z_ptr, double* r, double* jr, double* c,
                double* jc) const override {
    const int n = p_.size();
    Eigen::Map<const Eigen::VectorXd> z(z_ptr, n);
    if (r) Eigen::Map<Eigen::VectorXd>(r, n) = z - p_;
    if (jr) Eigen::Map<RowMajor>(jr, n, n).setIdentity();
    if (c) std::fill(c, c + num_constraints_, constant_constraint_);
    if (jc) std::fill(jc, jc + num_constraints_ * n, 0.0);
    return true;
  }

 private:
  Eigen::VectorXd p_, lower_, upper_;
  double constant_constraint_;
  int num_constraints_;
};

// Rosenbrock as least squares, r = [10 (z1 - z0^2), 1 - z0], inside the unit
// disk: the unconstrained minimum (1, 1) is cut off.
class DiskRosenbrock final : public NlpProblem {
 public:
  int NumVariables() const override { return 2; }
  int NumResiduals() const override { return 2; }
  int NumConstraints() const override { return 1; }
  void Bounds(double* lower, double* upper) const override {
    lower[0] = lower[1] = -2.0;
    upper[0] = upper[1] = 2.0;
  }
  bool Evaluate(const double* z, double* r, double* jr, double* c,
                double* jc) const override {
    if (r) {
      r[0] = 10.0 * (z[1] - z[0] * z[0]);
      r[1] = 1.0 - z[0];
    }
    if (jr) {
      jr[0] = -20.0 * z[0];
      jr[1] = 10.0;
      jr[2] = -1.0;
      jr[3] = 0.0;
    }
    if (c) c[0] = z[0] * z[0] + z[1] * z[1] - 1.0;
    if (jc) {
      jc[0] = 2.0 * z[0];
      jc[1] = 2.0 * z[1];
    }
    return true;
  }
};

// A small MPC: a 2-D double integrator (position p, velocity v, input u
// bounded by a_max) steered over K steps towards a goal past a disk
// obstacle, one "stay outside the disk" constraint per step. z holds the K
// inputs; residuals are the position errors and the weighted inputs.
class DoubleIntegratorMpc final : public NlpProblem {
 public:
  explicit DoubleIntegratorMpc(int steps = 20, double sleep_seconds = 0.0,
                               double goal_y = 0.0)
      : steps_(steps), sleep_seconds_(sleep_seconds), goal_y_(goal_y) {}
  int NumVariables() const override { return 2 * steps_; }
  int NumResiduals() const override { return 4 * steps_; }
  int NumConstraints() const override { return steps_; }
  void Bounds(double* lower, double* upper) const override {
    std::fill(lower, lower + 2 * steps_, -kAccelerationMax);
    std::fill(upper, upper + 2 * steps_, kAccelerationMax);
  }
  bool Evaluate(const double* z, double* r, double* jr, double* c,
                double* jc) const override {
    if (sleep_seconds_ > 0.0) {
      std::this_thread::sleep_for(
          std::chrono::duration<double>(sleep_seconds_));
    }
    const int n = 2 * steps_;
    const Eigen::Vector2d goal(5.0, goal_y_), obstacle(2.5, -0.3);
    if (jr) std::fill(jr, jr + 4 * steps_ * n, 0.0);
    if (jc) std::fill(jc, jc + steps_ * n, 0.0);
    for (int k = 1; k <= steps_; ++k) {
      // p_k = p_0 + sum_{j<k} (k - j - 1/2) dt^2 u_j  (v_0 = 0, p_0 = 0).
      Eigen::Vector2d p = Eigen::Vector2d::Zero();
      for (int j = 0; j < k; ++j) {
        const double w = (k - j - 0.5) * kDt * kDt;
        p += w * Eigen::Vector2d(z[2 * j], z[2 * j + 1]);
      }
      const int row = 2 * (k - 1);
      if (r) {
        r[row] = p[0] - goal[0];
        r[row + 1] = p[1] - goal[1];
      }
      const Eigen::Vector2d d = p - obstacle;
      if (c) c[k - 1] = kRadius * kRadius - d.squaredNorm();
      for (int j = 0; j < k; ++j) {
        const double w = (k - j - 0.5) * kDt * kDt;
        if (jr) {
          jr[row * n + 2 * j] = w;
          jr[(row + 1) * n + 2 * j + 1] = w;
        }
        if (jc) {
          jc[(k - 1) * n + 2 * j] = -2.0 * d[0] * w;
          jc[(k - 1) * n + 2 * j + 1] = -2.0 * d[1] * w;
        }
      }
    }
    for (int i = 0; i < n; ++i) {
      if (r) r[2 * steps_ + i] = kInputWeight * z[i];
      if (jr) jr[(2 * steps_ + i) * n + i] = kInputWeight;
    }
    return true;
  }

 private:
  static constexpr double kDt = 0.25;
  static constexpr double kRadius = 1.0;
  static constexpr double kAccelerationMax = 1.5;
  static constexpr double kInputWeight = 0.3;
  int steps_;
  double sleep_seconds_;
  double goal_y_;
};

// Evaluate fails everywhere (mode 0) or returns NaN residuals (mode 1).
class BrokenProblem final : public NlpProblem {
 public:
  explicit BrokenProblem(int mode) : mode_(mode) {}
  int NumVariables() const override { return 3; }
  int NumResiduals() const override { return 3; }
  int NumConstraints() const override { return 1; }
  void Bounds(double* lower, double* upper) const override {
    std::fill(lower, lower + 3, -1.0);
    std::fill(upper, upper + 3, 1.0);
  }
  bool Evaluate(const double* z, double* r, double* jr, double* c,
                double* jc) const override {
    if (mode_ == 0) return false;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    if (r) std::fill(r, r + 3, nan);
    if (jr) std::fill(jr, jr + 9, 1.0);
    if (c) c[0] = -1.0;
    if (jc) std::fill(jc, jc + 3, 0.0);
    return true;
  }

 private:
  int mode_;
};

// Another problem as it is; the wrappers below derive from it to change
// Evaluate alone.
class ForwardingProblem : public NlpProblem {
 public:
  explicit ForwardingProblem(const NlpProblem& inner) : inner_(inner) {}
  int NumVariables() const override { return inner_.NumVariables(); }
  int NumResiduals() const override { return inner_.NumResiduals(); }
  int NumConstraints() const override { return inner_.NumConstraints(); }
  void Bounds(double* lower, double* upper) const override {
    inner_.Bounds(lower, upper);
  }
  bool Evaluate(const double* z, double* r, double* jr, double* c,
                double* jc) const override {
    return inner_.Evaluate(z, r, jr, c, jc);
  }

 private:
  const NlpProblem& inner_;
};

// A problem whose first Evaluate throws; later ones succeed, so a solver
// that catches the exception can still evaluate the point it returns.
class ThrowingOnceProblem final : public ForwardingProblem {
 public:
  using ForwardingProblem::ForwardingProblem;
  bool Evaluate(const double* z, double* r, double* jr, double* c,
                double* jc) const override {
    if (!thrown_) {
      thrown_ = true;
      throw std::runtime_error("evaluation exploded");
    }
    return ForwardingProblem::Evaluate(z, r, jr, c, jc);
  }

 private:
  mutable bool thrown_ = false;
};

// DiskProjection whose Evaluate fails outside ||z|| < 1.5: the solution
// p / ||p|| is inside, the target p is not.
class DiskProjectionFailingFarOut final : public NlpProblem {
 public:
  explicit DiskProjectionFailingFarOut(Eigen::VectorXd p)
      : disk_(std::move(p)) {}
  int NumVariables() const override { return disk_.NumVariables(); }
  int NumResiduals() const override { return disk_.NumResiduals(); }
  int NumConstraints() const override { return 1; }
  void Bounds(double* lower, double* upper) const override {
    disk_.Bounds(lower, upper);
  }
  bool Evaluate(const double* z, double* r, double* jr, double* c,
                double* jc) const override {
    if (Eigen::Map<const Eigen::VectorXd>(z, NumVariables()).norm() >= 1.5) {
      return false;
    }
    return disk_.Evaluate(z, r, jr, c, jc);
  }

 private:
  DiskProjection disk_;
};

// Independent recomputation of what the summary reports.
double Cost(const NlpProblem& problem, const Eigen::VectorXd& z) {
  Eigen::VectorXd r(problem.NumResiduals()), c(problem.NumConstraints());
  EXPECT_TRUE(problem.Evaluate(z.data(), r.data(), nullptr, c.data(), nullptr));
  return 0.5 * r.squaredNorm();
}

double Violation(const NlpProblem& problem, const Eigen::VectorXd& z) {
  Eigen::VectorXd r(problem.NumResiduals()), c(problem.NumConstraints());
  EXPECT_TRUE(problem.Evaluate(z.data(), r.data(), nullptr, c.data(), nullptr));
  return c.size() > 0 ? std::max(0.0, c.maxCoeff()) : 0.0;
}

::testing::AssertionResult FiniteAndInBounds(const NlpProblem& problem,
                                             const Eigen::VectorXd& z) {
  Eigen::VectorXd lower(z.size()), upper(z.size());
  problem.Bounds(lower.data(), upper.data());
  for (int i = 0; i < z.size(); ++i) {
    if (!std::isfinite(z[i]) || z[i] < lower[i] || z[i] > upper[i]) {
      return ::testing::AssertionFailure()
             << "z[" << i << "] = " << z[i] << " not in [" << lower[i] << ", "
             << upper[i] << "]";
    }
  }
  return ::testing::AssertionSuccess();
}

// Default options with a wall-time cap far above any solve here, so that
// convergence tests do not depend on the machine's load.
NlpSolverOptions TestOptions() {
  NlpSolverOptions options;
  options.max_time_seconds = 30.0;
  return options;
}

std::unique_ptr<NlpSolver> MakeSolver(
    const std::string& name, const NlpSolverOptions& options = TestOptions()) {
  std::string error;
  std::unique_ptr<NlpSolver> solver = CreateNlpSolver(name, options, &error);
  EXPECT_NE(solver, nullptr) << error;
  return solver;
}

// The solvers that enforce constraints exactly (to constraint_tolerance).
std::vector<std::string> ExactSolverNames() {
  std::vector<std::string> names = {"ceres_al", "sqp"};
#ifdef RISKMPC_WITH_IPOPT
  names.push_back("ipopt");
#endif
  return names;
}

class NlpSolverTest : public ::testing::TestWithParam<std::string> {
 protected:
  bool IsExact() const { return GetParam() != "ceres_penalty"; }
};

TEST_P(NlpSolverTest, ProjectsOntoTheUnitDiskFromOutsideAndInside) {
  auto solver = MakeSolver(GetParam());
  ASSERT_NE(solver, nullptr);
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(2.0, -1.0, 0.5), Eigen::Vector3d(0.3, 0.2, -0.4)}) {
    DiskProjection problem(p);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(3);
    const SolverSummary s = solver->Solve(problem, z.data(), nullptr);
    const Eigen::Vector3d expected = p / std::max(1.0, p.norm());
    // The penalty misses an active constraint by O(1/rho).
    const double tol = IsExact() || p.norm() <= 1.0 ? 1e-4 : 1e-3;
    EXPECT_LT((z - expected).norm(), tol) << s.BriefReport();
    EXPECT_NEAR(s.cost, Cost(problem, z), 1e-12);
    EXPECT_NEAR(s.max_violation, Violation(problem, z), 1e-12);
    if (IsExact()) {
      EXPECT_EQ(s.termination, SolverTermination::kConverged)
          << s.BriefReport();
    }
  }
}

TEST_P(NlpSolverTest, ProjectsOntoABoxWithoutConstraints) {
  auto solver = MakeSolver(GetParam());
  ASSERT_NE(solver, nullptr);
  Eigen::VectorXd p(4), lower(4), upper(4);
  p << 3.0, -2.0, 0.5, 7.0;
  lower << -1.0, -1.0, -1.0, -kInf;
  upper << 1.0, 1.0, 1.0, 2.0;
  BoxProjection problem(p, lower, upper);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(4);
  const SolverSummary s = solver->Solve(problem, z.data(), nullptr);
  EXPECT_EQ(s.termination, SolverTermination::kConverged) << s.BriefReport();
  EXPECT_TRUE(FiniteAndInBounds(problem, z));
  const Eigen::VectorXd expected = p.cwiseMax(lower).cwiseMin(upper);
  // Ceres stops on the relative cost change (function_tolerance = 1e-8).
  EXPECT_LT((z - expected).norm(), 1e-4) << s.BriefReport();
}

TEST_P(NlpSolverTest, DeclaresAConstantlyViolatedConstraintInfeasible) {
  auto solver = MakeSolver(GetParam());
  ASSERT_NE(solver, nullptr);
  const Eigen::VectorXd p = Eigen::VectorXd::Constant(3, 0.5);
  BoxProjection problem(p, -Eigen::VectorXd::Ones(3), Eigen::VectorXd::Ones(3),
                        /*constant_constraint=*/1.0, /*num_constraints=*/2);
  Eigen::VectorXd z = Eigen::VectorXd::Constant(3, 5.0);  // outside the box
  const SolverSummary s = solver->Solve(problem, z.data(), nullptr);
  EXPECT_EQ(s.termination, SolverTermination::kInfeasible) << s.BriefReport();
  EXPECT_TRUE(FiniteAndInBounds(problem, z));
  EXPECT_DOUBLE_EQ(s.max_violation, 1.0);
  EXPECT_FALSE(s.IsUsable(1e-4));
}

TEST_P(NlpSolverTest, ReportsAFailingEvaluationAsFailedWithAFinitePoint) {
  auto solver = MakeSolver(GetParam());
  ASSERT_NE(solver, nullptr);
  for (int mode : {0, 1}) {
    BrokenProblem problem(mode);
    Eigen::VectorXd z(3);
    z << 0.5, std::numeric_limits<double>::quiet_NaN(), 4.0;
    const SolverSummary s = solver->Solve(problem, z.data(), nullptr);
    EXPECT_EQ(s.termination, SolverTermination::kFailed) << s.BriefReport();
    EXPECT_TRUE(FiniteAndInBounds(problem, z));
    EXPECT_FALSE(s.IsUsable(1e-4));
    EXPECT_FALSE(std::isnan(s.cost));
    EXPECT_FALSE(s.message.empty());
  }
}

TEST_P(NlpSolverTest, RejectsAnInvalidProblemWithoutTouchingZ) {
  auto solver = MakeSolver(GetParam());
  ASSERT_NE(solver, nullptr);
  BoxProjection problem(Eigen::Vector2d::Zero(), Eigen::Vector2d(1.0, 0.0),
                        Eigen::Vector2d(0.0, 1.0));  // lower[0] > upper[0]
  Eigen::VectorXd z(2);
  z << 7.0, -7.0;
  const SolverSummary s = solver->Solve(problem, z.data(), nullptr);
  EXPECT_EQ(s.termination, SolverTermination::kFailed);
  EXPECT_NE(s.message.find("NlpProblem.Bounds(): lower[0]"), std::string::npos)
      << s.message;
  EXPECT_EQ(z, Eigen::Vector2d(7.0, -7.0));
}

TEST_P(NlpSolverTest, ReportsAThrowingEvaluationAsFailedWithAFinitePoint) {
  auto solver = MakeSolver(GetParam());
  ASSERT_NE(solver, nullptr);
  const BoxProjection box(Eigen::Vector2d(2.0, -3.0),
                          Eigen::Vector2d(-1.0, -1.0),
                          Eigen::Vector2d(1.0, 1.0));
  ThrowingOnceProblem problem(box);
  Eigen::VectorXd z = Eigen::Vector2d(0.5, 0.5);
  const SolverSummary s = solver->Solve(problem, z.data(), nullptr);
  EXPECT_EQ(s.termination, SolverTermination::kFailed) << s.BriefReport();
  EXPECT_TRUE(FiniteAndInBounds(problem, z));
  EXPECT_TRUE(std::isfinite(s.cost));
  EXPECT_NE(s.message.find(" evaluations)"), std::string::npos) << s.message;
}

TEST_P(NlpSolverTest, RecoversFromEvaluationFailuresAwayFromTheSolution) {
  auto solver = MakeSolver(GetParam());
  ASSERT_NE(solver, nullptr);
  const Eigen::Vector2d p(3.0, 4.0);
  DiskProjectionFailingFarOut problem(p);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(2);
  const SolverSummary s = solver->Solve(problem, z.data(), nullptr);
  EXPECT_NE(s.termination, SolverTermination::kFailed) << s.BriefReport();
  // Accuracy of the stopping tests (violation 1e-4, relative stationarity
  // 1e-3 for ceres_al, O(1/rho) for the penalty).
  EXPECT_LT((z - p / p.norm()).norm(), 1e-3) << s.BriefReport();
}

TEST_P(NlpSolverTest, StopsAtTheIterationCap) {
  NlpSolverOptions options = TestOptions();
  options.max_iterations = 2;
  auto solver = MakeSolver(GetParam(), options);
  ASSERT_NE(solver, nullptr);
  DoubleIntegratorMpc problem;
  Eigen::VectorXd z = Eigen::VectorXd::Zero(problem.NumVariables());
  const SolverSummary s = solver->Solve(problem, z.data(), nullptr);
  EXPECT_EQ(s.termination, SolverTermination::kMaxIterations)
      << s.BriefReport();
  EXPECT_LE(s.iterations, 2);
  EXPECT_TRUE(FiniteAndInBounds(problem, z));
}

TEST_P(NlpSolverTest, StopsAtTheWallTimeCap) {
  NlpSolverOptions options = TestOptions();
  options.max_time_seconds = 0.02;
  auto solver = MakeSolver(GetParam(), options);
  ASSERT_NE(solver, nullptr);
  DoubleIntegratorMpc problem(20, /*sleep_seconds=*/0.003);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(problem.NumVariables());
  const SolverSummary s = solver->Solve(problem, z.data(), nullptr);
  EXPECT_EQ(s.termination, SolverTermination::kMaxTime) << s.BriefReport();
  // One iteration (a few evaluations) may run past the cap.
  // An uncapped solve takes > 0.4 s here (> 100 evaluations of 3 ms).
  EXPECT_LT(s.time_seconds, options.max_time_seconds + 0.25);
  EXPECT_TRUE(FiniteAndInBounds(problem, z));
}

TEST_P(NlpSolverTest, ReportsTheViolationOfTheReturnedPointHonestly) {
  auto solver = MakeSolver(GetParam());
  ASSERT_NE(solver, nullptr);
  DoubleIntegratorMpc problem;
  Eigen::VectorXd z = Eigen::VectorXd::Zero(problem.NumVariables());
  const SolverSummary s = solver->Solve(problem, z.data(), nullptr);
  EXPECT_TRUE(FiniteAndInBounds(problem, z));
  EXPECT_NEAR(s.max_violation, Violation(problem, z), 1e-12);
  EXPECT_NEAR(s.cost, Cost(problem, z), 1e-9 * (1.0 + s.cost));
  if (s.termination == SolverTermination::kConverged) {
    EXPECT_LE(s.max_violation, 1e-4);
  }
  if (s.max_violation > 1e-4) {
    EXPECT_NE(s.termination, SolverTermination::kConverged);
    EXPECT_FALSE(s.IsUsable(1e-4));
  }
}

TEST_P(NlpSolverTest, SplitsItsTimeIntoEvaluationsLinearAlgebraAndTheRest) {
  // Every evaluation sleeps 1 ms: the evaluations' share has a floor.
  constexpr double kSleep = 1e-3;
  NlpSolverOptions options = TestOptions();
  options.max_iterations = 5;
  auto solver = MakeSolver(GetParam(), options);
  ASSERT_NE(solver, nullptr);
  DoubleIntegratorMpc problem(10, kSleep);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(problem.NumVariables());
  const SolverSummary s = solver->Solve(problem, z.data(), nullptr);
  ASSERT_NE(s.termination, SolverTermination::kFailed) << s.BriefReport();
  // The number of evaluations closes the message: "... (N evaluations)".
  const size_t open = s.message.rfind('(');
  ASSERT_NE(open, std::string::npos) << s.message;
  const int evaluations = std::stoi(s.message.substr(open + 1));
  ASSERT_GT(evaluations, 0);
  EXPECT_GE(s.evaluation_time_seconds, evaluations * kSleep) << s.message;
  EXPECT_LE(s.evaluation_time_seconds, s.time_seconds);
  EXPECT_GT(s.linear_solver_time_seconds, 0.0) << s.BriefReport();
  // Disjoint parts of the solve (Ceres and IPOPT time their linear algebra
  // with their own clocks: a microsecond of slack).
  EXPECT_LE(s.evaluation_time_seconds + s.linear_solver_time_seconds,
            s.time_seconds + 1e-6);
}

INSTANTIATE_TEST_SUITE_P(AllSolvers, NlpSolverTest,
                         ::testing::ValuesIn(NlpSolverNames()),
                         [](const auto& info) { return info.param; });

class ExactNlpSolverTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ExactNlpSolverTest, FindsTheClosedFormDiskMultiplier) {
  auto solver = MakeSolver(GetParam());
  ASSERT_NE(solver, nullptr);
  const Eigen::Vector2d p(1.5, 2.0);  // ||p|| = 2.5, lambda* = 0.75
  DiskProjection problem(p);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(2);
  SolverWarmStart warm;
  const SolverSummary s = solver->Solve(problem, z.data(), &warm);
  ASSERT_EQ(s.termination, SolverTermination::kConverged) << s.BriefReport();
  ASSERT_EQ(warm.multipliers.size(), 1);
  EXPECT_NEAR(warm.multipliers[0], 0.75, 1e-3);
}

TEST_P(ExactNlpSolverTest, MeetsTheKktConditionsOfTheDiskRosenbrock) {
  auto solver = MakeSolver(GetParam());
  ASSERT_NE(solver, nullptr);
  DiskRosenbrock problem;
  Eigen::VectorXd z = Eigen::VectorXd::Zero(2);
  const SolverSummary s = solver->Solve(problem, z.data(), nullptr);
  ASSERT_EQ(s.termination, SolverTermination::kConverged) << s.BriefReport();
  EXPECT_LE(Violation(problem, z), 1e-4);
  // Active constraint with grad f = -lambda grad c, lambda > 0.
  Eigen::Vector2d r, c_grad;
  Eigen::Matrix2d jr;
  double c;
  problem.Evaluate(z.data(), r.data(), jr.data(), &c, c_grad.data());
  // The row-major Jacobian read column-major is J^T.
  const Eigen::Vector2d grad = jr * r;
  EXPECT_NEAR(c, 0.0, 1e-4);
  const double lambda = -grad.dot(c_grad) / c_grad.squaredNorm();
  EXPECT_GT(lambda, 0.0);
  EXPECT_LT((grad + lambda * c_grad).norm(), 1e-3) << s.BriefReport();
}

TEST_P(ExactNlpSolverTest, WarmStartFromTheSolutionNeedsFewerIterations) {
  auto solver = MakeSolver(GetParam());
  ASSERT_NE(solver, nullptr);
  DiskRosenbrock problem;
  Eigen::VectorXd z(2);
  z << -1.0, 1.0;
  SolverWarmStart warm;
  const SolverSummary cold = solver->Solve(problem, z.data(), &warm);
  ASSERT_EQ(cold.termination, SolverTermination::kConverged)
      << cold.BriefReport();
  const SolverSummary hot = solver->Solve(problem, z.data(), &warm);
  ASSERT_EQ(hot.termination, SolverTermination::kConverged)
      << hot.BriefReport();
  EXPECT_LT(hot.iterations, cold.iterations)
      << cold.BriefReport() << " | " << hot.BriefReport();
  EXPECT_NEAR(hot.cost, cold.cost, 1e-3 * cold.cost);
}

TEST_P(ExactNlpSolverTest, WarmStartOnTheObstacleMpcNeedsFewerIterations) {
  NlpSolverOptions options = TestOptions();
  options.max_iterations = 500;
  auto solver = MakeSolver(GetParam(), options);
  ASSERT_NE(solver, nullptr);
  DoubleIntegratorMpc problem;
  Eigen::VectorXd z = Eigen::VectorXd::Zero(problem.NumVariables());
  SolverWarmStart warm;
  const SolverSummary cold = solver->Solve(problem, z.data(), &warm);
  ASSERT_EQ(cold.termination, SolverTermination::kConverged)
      << cold.BriefReport();
  const SolverSummary hot = solver->Solve(problem, z.data(), &warm);
  ASSERT_EQ(hot.termination, SolverTermination::kConverged)
      << hot.BriefReport();
  EXPECT_LT(hot.iterations, cold.iterations);
  EXPECT_NEAR(hot.cost, cold.cost, 1e-4 * cold.cost);
}

// The closed-loop case: the next problem differs a little from the last one.
TEST_P(ExactNlpSolverTest, WarmStartOnAPerturbedMpcNeedsFewerIterations) {
  NlpSolverOptions options = TestOptions();
  options.max_iterations = 500;
  auto solver = MakeSolver(GetParam(), options);
  ASSERT_NE(solver, nullptr);
  DoubleIntegratorMpc first(20, 0.0, /*goal_y=*/0.0);
  DoubleIntegratorMpc second(20, 0.0, /*goal_y=*/0.1);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(first.NumVariables());
  SolverWarmStart warm;
  ASSERT_EQ(solver->Solve(first, z.data(), &warm).termination,
            SolverTermination::kConverged);
  const SolverSummary hot = solver->Solve(second, z.data(), &warm);
  Eigen::VectorXd z_cold = Eigen::VectorXd::Zero(second.NumVariables());
  const SolverSummary cold = solver->Solve(second, z_cold.data(), nullptr);
  ASSERT_EQ(hot.termination, SolverTermination::kConverged)
      << hot.BriefReport();
  ASSERT_EQ(cold.termination, SolverTermination::kConverged)
      << cold.BriefReport();
  EXPECT_LT(hot.iterations, cold.iterations)
      << cold.BriefReport() << " | " << hot.BriefReport();
  EXPECT_NEAR(hot.cost, cold.cost, 0.01 * cold.cost);
}

INSTANTIATE_TEST_SUITE_P(ExactSolvers, ExactNlpSolverTest,
                         ::testing::ValuesIn(ExactSolverNames()),
                         [](const auto& info) { return info.param; });

#ifdef RISKMPC_WITH_IPOPT
// IPOPT's optimum is the reference for the augmented Lagrangian and SQP.
class AgreesWithIpopt : public ::testing::TestWithParam<std::string> {};

TEST_P(AgreesWithIpopt, OnTheDiskRosenbrock) {
  DiskRosenbrock problem;
  double costs[2];
  int k = 0;
  for (const std::string& name : {GetParam(), std::string("ipopt")}) {
    auto solver = MakeSolver(name);
    ASSERT_NE(solver, nullptr);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(2);
    const SolverSummary s = solver->Solve(problem, z.data(), nullptr);
    EXPECT_EQ(s.termination, SolverTermination::kConverged)
        << name << ": " << s.BriefReport();
    EXPECT_LE(Violation(problem, z), 1e-4) << name;
    costs[k++] = Cost(problem, z);
  }
  EXPECT_NEAR(costs[0], costs[1], 0.01 * costs[1]);
}

TEST_P(AgreesWithIpopt, OnTheObstacleMpc) {
  DoubleIntegratorMpc problem;
  NlpSolverOptions options = TestOptions();
  options.max_iterations = 500;
  double costs[2];
  int k = 0;
  for (const std::string& name : {GetParam(), std::string("ipopt")}) {
    auto solver = MakeSolver(name, options);
    ASSERT_NE(solver, nullptr);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(problem.NumVariables());
    const SolverSummary s = solver->Solve(problem, z.data(), nullptr);
    EXPECT_EQ(s.termination, SolverTermination::kConverged)
        << name << ": " << s.BriefReport();
    EXPECT_TRUE(FiniteAndInBounds(problem, z));
    EXPECT_LE(Violation(problem, z), 1e-4) << name;
    costs[k++] = Cost(problem, z);
  }
  EXPECT_NEAR(costs[0], costs[1], 0.01 * costs[1]);
}

INSTANTIATE_TEST_SUITE_P(LocalSolvers, AgreesWithIpopt,
                         ::testing::Values("ceres_al", "sqp"),
                         [](const auto& info) { return info.param; });

// IPOPT 3.11's MUMPS keeps global state: solves from two threads at once
// crashed the ablation runner with --jobs=2 before they were serialised.
TEST(IpoptSolver, SolvesFromTwoThreadsAtOnce) {
  NlpSolverOptions options = TestOptions();
  options.max_iterations = 500;
  std::vector<double> costs(2, 0.0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t) {
    threads.emplace_back([&, t] {
      auto solver = MakeSolver("ipopt", options);
      DoubleIntegratorMpc problem;
      for (int i = 0; i < 10; ++i) {
        Eigen::VectorXd z = Eigen::VectorXd::Zero(problem.NumVariables());
        costs[t] = solver->Solve(problem, z.data(), nullptr).cost;
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_GT(costs[0], 0.0);
  EXPECT_DOUBLE_EQ(costs[0], costs[1]);
}

// The alternative Ceres and IPOPT configurations reach the same optimum.
TEST(NlpSolverOptions, AlternativeConfigurationsAgreeOnTheObstacleMpc) {
  DoubleIntegratorMpc problem;
  std::vector<std::pair<std::string, NlpSolverOptions>> configurations;
  NlpSolverOptions options = TestOptions();
  options.max_iterations = 500;
  configurations.emplace_back("ipopt", options);
  NlpSolverOptions dogleg = options;
  dogleg.trust_region = "dogleg";
  configurations.emplace_back("ceres_al", dogleg);
  NlpSolverOptions cholesky = options;
  cholesky.linear_solver = "dense_normal_cholesky";
  configurations.emplace_back("ceres_al", cholesky);
  NlpSolverOptions limited_memory = options;
  limited_memory.ipopt_hessian = "limited-memory";
  configurations.emplace_back("ipopt", limited_memory);
  NlpSolverOptions no_line_search = options;
  no_line_search.ceres_line_search = false;
  configurations.emplace_back("ceres_al", no_line_search);
  for (const char* interpolation : {"quadratic", "bisection"}) {
    NlpSolverOptions values_only = options;
    values_only.ceres_line_search_interpolation = interpolation;
    configurations.emplace_back("ceres_al", values_only);
  }
  for (const char* qp :
       {"dual_active_set", "dual_active_set_cold", "interior_point"}) {
    NlpSolverOptions sqp = options;
    sqp.sqp_qp_solver = qp;
    configurations.emplace_back("sqp", sqp);
  }
  double reference = 0.0;
  for (size_t i = 0; i < configurations.size(); ++i) {
    auto solver = MakeSolver(configurations[i].first, configurations[i].second);
    ASSERT_NE(solver, nullptr);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(problem.NumVariables());
    const SolverSummary s = solver->Solve(problem, z.data(), nullptr);
    EXPECT_EQ(s.termination, SolverTermination::kConverged)
        << i << ": " << s.BriefReport();
    EXPECT_LE(Violation(problem, z), 1e-4) << i;
    if (i == 0) reference = s.cost;
    EXPECT_NEAR(s.cost, reference, 0.01 * reference) << i;
  }
}

#endif

// Counts the evaluations a solver asks of the problem, with and without the
// residual Jacobian.
class CountingProblem final : public ForwardingProblem {
 public:
  using ForwardingProblem::ForwardingProblem;
  bool Evaluate(const double* z, double* r, double* jr, double* c,
                double* jc) const override {
    ++(jr != nullptr ? with_jacobian : without_jacobian);
    return ForwardingProblem::Evaluate(z, r, jr, c, jc);
  }
  mutable int with_jacobian = 0;
  mutable int without_jacobian = 0;
};

// Ceres' cubic backtracking needs the gradient at every line-search
// candidate, so every trust-region iteration evaluates the Jacobian at least
// once. The quadratic and bisection ones need values only: the Jacobian is
// evaluated where a step is accepted (and where a solve starts), so at most
// once per iteration. All three reach the same optimum.
TEST(NlpSolverOptions,
     ValueOnlyLineSearchesAskForAtMostOneJacobianPerIteration) {
  DoubleIntegratorMpc inner;
  for (const std::string solver_name : {"ceres_al", "ceres_penalty"}) {
    NlpSolverOptions options = TestOptions();
    options.max_iterations = 500;
    double cubic_cost = 0.0;
    for (const std::string interpolation :
         {"cubic", "quadratic", "bisection"}) {
      options.ceres_line_search_interpolation = interpolation;
      auto solver = MakeSolver(solver_name, options);
      ASSERT_NE(solver, nullptr);
      CountingProblem problem(inner);
      Eigen::VectorXd z = Eigen::VectorXd::Zero(problem.NumVariables());
      const SolverSummary s = solver->Solve(problem, z.data(), nullptr);
      const std::string what =
          solver_name + " " + interpolation + ": " + s.BriefReport() + ", " +
          std::to_string(problem.with_jacobian) + " with Jacobians, " +
          std::to_string(problem.without_jacobian) + " without";
      // The penalty form stops a little outside the constraint (rho = 1e4).
      if (solver_name == "ceres_al") {
        EXPECT_EQ(s.termination, SolverTermination::kConverged) << what;
      }
      ASSERT_GT(s.iterations, 10) << what;
      if (interpolation == "cubic") {
        cubic_cost = s.cost;
        EXPECT_GT(problem.with_jacobian, s.iterations) << what;
      } else {
        EXPECT_LE(problem.with_jacobian, s.iterations + s.outer_iterations)
            << what;
        EXPECT_GT(problem.without_jacobian, 0) << what;
        EXPECT_NEAR(s.cost, cubic_cost, 0.01 * cubic_cost) << what;
      }
    }
  }
}

// The warm start of sqp's QPs changes their path, not their solutions:
// with and without it, sqp takes the same iterations to the same point (to
// round-off), from zero and from the warm start of a nearby problem, whose
// first QP the warm-start multipliers guess.
TEST(SqpSolver, TakesTheSameIteratesWithWarmAndColdStartedQps) {
  DoubleIntegratorMpc first(20, 0.0, /*goal_y=*/0.0);
  DoubleIntegratorMpc second(20, 0.0, /*goal_y=*/0.1);
  Eigen::VectorXd z[2];
  SolverSummary summary[2][2];
  const char* qp_solvers[2] = {"dual_active_set", "dual_active_set_cold"};
  for (int i = 0; i < 2; ++i) {
    NlpSolverOptions options = TestOptions();
    options.max_iterations = 500;
    options.sqp_qp_solver = qp_solvers[i];
    auto solver = MakeSolver("sqp", options);
    ASSERT_NE(solver, nullptr);
    z[i] = Eigen::VectorXd::Zero(first.NumVariables());
    SolverWarmStart warm;
    summary[i][0] = solver->Solve(first, z[i].data(), &warm);
    ASSERT_GT((warm.multipliers.array() > 0.0).count(), 0)
        << "no active constraint to guess from";
    summary[i][1] = solver->Solve(second, z[i].data(), &warm);
    for (const SolverSummary& s : summary[i]) {
      ASSERT_EQ(s.termination, SolverTermination::kConverged)
          << qp_solvers[i] << ": " << s.BriefReport();
    }
  }
  for (int k = 0; k < 2; ++k) {
    EXPECT_GT(summary[0][k].iterations, 0) << k;
    EXPECT_EQ(summary[0][k].iterations, summary[1][k].iterations) << k;
    EXPECT_NEAR(summary[0][k].cost, summary[1][k].cost,
                1e-9 * summary[1][k].cost)
        << k;
  }
  EXPECT_LT((z[0] - z[1]).lpNorm<Eigen::Infinity>(),
            1e-8 * (1.0 + z[1].lpNorm<Eigen::Infinity>()));
}

TEST(CeresPenaltySolver, ViolatesLessWithALargerPenaltyWeight) {
  DoubleIntegratorMpc problem;
  double violation[2];
  int k = 0;
  for (double rho : {1e2, 1e5}) {
    NlpSolverOptions options = TestOptions();
    options.penalty_weight = rho;
    auto solver = MakeSolver("ceres_penalty", options);
    ASSERT_NE(solver, nullptr);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(problem.NumVariables());
    const SolverSummary s = solver->Solve(problem, z.data(), nullptr);
    violation[k++] = s.max_violation;
  }
  EXPECT_GT(violation[0], 0.0);  // rho = 100 cannot hold an active obstacle.
  EXPECT_LT(violation[1], violation[0]);
}
TEST(NlpSolverRegistry, ListsTheBuiltinsAndRejectsUnknownNames) {
  const std::vector<std::string> names = NlpSolverNames();
  for (const std::string& name : ExactSolverNames()) {
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end());
  }
  EXPECT_NE(std::find(names.begin(), names.end(), "ceres_penalty"),
            names.end());
  std::string error;
  EXPECT_EQ(CreateNlpSolver("snopt", NlpSolverOptions(), &error), nullptr);
  EXPECT_NE(error.find("snopt"), std::string::npos);
  EXPECT_FALSE(RegisterNlpSolver("ceres_al", [](const NlpSolverOptions& o) {
    return CreateNlpSolver("ceres_penalty", o, nullptr);
  }));
}

TEST(NlpSolverOptions, RejectsBadValuesNamingTheField) {
  struct Case {
    std::function<void(NlpSolverOptions*)> set;
    std::string field;
  };
  const std::vector<Case> cases = {
      {[](NlpSolverOptions* o) { o->max_iterations = 0; }, "max_iterations"},
      {[](NlpSolverOptions* o) { o->max_time_seconds = -1.0; },
       "max_time_seconds"},
      {[](NlpSolverOptions* o) { o->constraint_tolerance = 0.0; },
       "constraint_tolerance"},
      {[](NlpSolverOptions* o) { o->trust_region = "newton"; }, "trust_region"},
      {[](NlpSolverOptions* o) { o->linear_solver = "sparse"; },
       "linear_solver"},
      {[](NlpSolverOptions* o) {
         o->ceres_line_search_interpolation = "wolfe";
       },
       "ceres_line_search_interpolation"},
      {[](NlpSolverOptions* o) {
         o->penalty_weight = std::numeric_limits<double>::quiet_NaN();
       },
       "penalty_weight"},
      {[](NlpSolverOptions* o) { o->al_penalty_growth = 1.0; },
       "al_penalty_growth"},
      {[](NlpSolverOptions* o) { o->al_max_penalty = 1.0; }, "al_max_penalty"},
      {[](NlpSolverOptions* o) { o->ipopt_limited_memory_history = 0; },
       "ipopt_limited_memory_history"},
      {[](NlpSolverOptions* o) { o->ipopt_hessian = "bfgs"; }, "ipopt_hessian"},
      {[](NlpSolverOptions* o) { o->sqp_qp_solver = "simplex"; },
       "sqp_qp_solver"},
  };
  EXPECT_TRUE(NlpSolverOptions().IsValid(nullptr));
  for (const Case& c : cases) {
    NlpSolverOptions options;
    c.set(&options);
    std::string error;
    EXPECT_FALSE(options.IsValid(&error)) << c.field;
    EXPECT_NE(error.find(c.field), std::string::npos) << error;
    EXPECT_EQ(CreateNlpSolver("ceres_al", options, &error), nullptr);
  }
}

}  // namespace
}  // namespace riskmpc
