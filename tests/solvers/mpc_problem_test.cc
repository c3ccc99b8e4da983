#include "riskmpc/solvers/mpc_problem.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "allocation_counter.h"
#include "riskmpc/core/kinematic_bicycle.h"
#include "riskmpc/core/safety_loss.h"
#include "riskmpc/solvers/nlp_solver.h"

namespace riskmpc {
namespace {

// A smooth learned-residual stand-in with state-dependent variance, so that
// covariances, loss spreads and every sensitivity are non-trivial.
class SmoothResidual final : public StochasticModel {
 public:
  int NumInputs() const override { return 6; }
  int NumOutputs() const override { return 4; }
  bool Predict(const double* xu, double* mean, double* var, double* dmean,
               double* dvar) const override {
    const double v = xu[3], d = xu[5], phi = xu[2];
    const double m[4] = {0.01 * std::sin(phi), 0.01 * std::cos(phi),
                         0.02 * v * d, -0.01 * v};
    const double s[4] = {1e-3 * (1 + 0.1 * v * v), 1e-3 * (1 + 0.1 * v * v),
                         1e-4 * (1 + d * d), 2e-4};
    for (int i = 0; i < 4; ++i) {
      if (mean) mean[i] = m[i];
      if (var) var[i] = s[i];
    }
    if (dmean) {
      std::fill(dmean, dmean + 24, 0.0);
      dmean[0 * 6 + 2] = 0.01 * std::cos(phi);
      dmean[1 * 6 + 2] = -0.01 * std::sin(phi);
      dmean[2 * 6 + 3] = 0.02 * d;
      dmean[2 * 6 + 5] = 0.02 * v;
      dmean[3 * 6 + 3] = -0.01;
    }
    if (dvar) {
      std::fill(dvar, dvar + 24, 0.0);
      dvar[0 * 6 + 3] = 2e-4 * v;
      dvar[1 * 6 + 3] = 2e-4 * v;
      dvar[2 * 6 + 5] = 2e-4 * d;
    }
    return true;
  }
};

constexpr int kHorizon = 15;

struct Instance {
  KinematicBicycleModel nominal;
  SmoothResidual residual;
  SafetyLoss loss{5.0};
  MpcStage stage;
};

// Ego at the origin heading +x at 5 m/s, reference along y = 0, an obstacle
// ahead slightly to the left moving slowly: the risk constraint is active.
std::unique_ptr<Instance> MakeInstance(bool with_obstacle, bool learned) {
  auto in = std::make_unique<Instance>();
  MpcStage& s = in->stage;
  s.propagation.nominal = &in->nominal;
  s.propagation.residual = learned ? &in->residual : nullptr;
  s.propagation.loss = &in->loss;
  s.propagation.x0 = EgoState(0, 0, 0, 5.0);
  s.propagation.horizon = kHorizon;
  for (int k = 0; k <= kHorizon; ++k) {
    s.reference.push_back(EgoState(0.5 * k, 0, 0, 5.0));
    s.lane_centres.push_back(Eigen::Vector2d(0.5 * k, 0));
    s.lane_normals.push_back(Eigen::Vector2d(0, 1));
  }
  s.right_limit = -2.0;
  s.left_limit = 6.0;
  if (with_obstacle) {
    ObstacleForecast f;
    for (int k = 0; k <= kHorizon; ++k) {
      f.means.push_back(ObstacleState(11.0 + 0.1 * k, 1.0, 0, 1.0));
      StateMatrix c = StateMatrix::Zero();
      c(0, 0) = c(1, 1) = 0.002 * k;
      f.covariances.push_back(c);
    }
    s.propagation.obstacles.push_back(f);
  }
  return in;
}

MpcProblemOptions Options() {
  MpcProblemOptions o;
  o.horizon = kHorizon;
  return o;
}

// Residual and constraint Jacobians at z against central differences.
void ExpectJacobiansMatchCentralDifferences(const MpcProblem& problem,
                                            const Eigen::VectorXd& z) {
  const int n = problem.NumVariables(), nr = problem.NumResiduals(),
            nc = problem.NumConstraints();
  RowMatrix jr(nr, n), jc(nc, n);
  Eigen::VectorXd r(nr), c(nc);
  ASSERT_TRUE(
      problem.Evaluate(z.data(), r.data(), jr.data(), c.data(), jc.data()));
  const double h = 1e-6;
  for (int j = 0; j < n; ++j) {
    Eigen::VectorXd zp = z, zm = z, rp(nr), rm(nr), cp(nc), cm(nc);
    zp[j] += h;
    zm[j] -= h;
    ASSERT_TRUE(
        problem.Evaluate(zp.data(), rp.data(), nullptr, cp.data(), nullptr));
    ASSERT_TRUE(
        problem.Evaluate(zm.data(), rm.data(), nullptr, cm.data(), nullptr));
    const Eigen::VectorXd dr = (rp - rm) / (2 * h), dc = (cp - cm) / (2 * h);
    for (int i = 0; i < nr; ++i) {
      EXPECT_NEAR(jr(i, j), dr[i], 1e-5 * (1 + std::abs(dr[i])))
          << "r" << i << " z" << j;
    }
    for (int i = 0; i < nc; ++i) {
      EXPECT_NEAR(jc(i, j), dc[i], 1e-4 * (1 + std::abs(dc[i])))
          << "c" << i << " z" << j;
    }
  }
}

// The learned instance with an obstacle and the expected cost, under the
// DR-CVaR bound and the propagator `propagation`; the problem refers to the
// plugins and the instance, which it owns alongside.
struct LearnedProblem {
  std::unique_ptr<Propagator> propagator;
  std::unique_ptr<RiskMeasure> risk;
  std::unique_ptr<Instance> instance;
  std::unique_ptr<MpcProblem> problem;
};

void MakeLearnedProblem(const std::string& propagation, LearnedProblem* out) {
  std::string error;
  out->propagator = CreatePropagator(propagation, PropagatorOptions(), &error);
  ASSERT_TRUE(out->propagator) << error;
  out->risk = CreateRiskMeasure("dr_cvar_bound", RiskOptions(), &error);
  ASSERT_TRUE(out->risk) << error;
  out->instance = MakeInstance(true, true);
  MpcProblemOptions o = Options();
  o.expected_cost = true;
  out->problem = std::make_unique<MpcProblem>(*out->propagator, *out->risk, o);
  ASSERT_TRUE(out->problem->SetStage(out->instance->stage, &error)) << error;
}

class MpcProblemTest : public ::testing::TestWithParam<std::string> {};

TEST_P(MpcProblemTest, JacobiansMatchCentralDifferences) {
  LearnedProblem learned;
  ASSERT_NO_FATAL_FAILURE(MakeLearnedProblem(GetParam(), &learned));
  const MpcProblem& problem = *learned.problem;
  const int n = problem.NumVariables();
  Eigen::VectorXd z(n);
  for (int i = 0; i < n; ++i)
    z[i] = (i % 2 == 0) ? 0.3 * std::sin(i) : 0.02 * std::cos(i);
  ExpectJacobiansMatchCentralDifferences(problem, z);
}

// An evaluation with or without Jacobians allocates nothing once the
// problem's workspace has its sizes (the first evaluation of each kind
// sizes it), for every propagator: solvers evaluate tens of times per
// control step.
TEST_P(MpcProblemTest, EvaluatesWithoutAllocatingOnceSized) {
  RISKMPC_SKIP_UNLESS_ALLOCATIONS_COUNTED();
  LearnedProblem learned;
  ASSERT_NO_FATAL_FAILURE(MakeLearnedProblem(GetParam(), &learned));
  const MpcProblem& problem = *learned.problem;
  const int n = problem.NumVariables(), nr = problem.NumResiduals(),
            nc = problem.NumConstraints();
  RowMatrix jr(nr, n), jc(nc, n);
  Eigen::VectorXd z(n), r(nr), c(nc);
  for (int round = 0; round < 3; ++round) {
    for (int i = 0; i < n; ++i) {
      z[i] = (i % 2 == 0) ? 0.3 * std::sin(i + round) : 0.02 * std::cos(i);
    }
    for (const bool with_jacobians : {true, false}) {
      long allocations;
      {
        testing_support::AllocationCounter counter;
        ASSERT_TRUE(problem.Evaluate(
            z.data(), r.data(), with_jacobians ? jr.data() : nullptr, c.data(),
            with_jacobians ? jc.data() : nullptr));
        allocations = counter.count();
      }
      if (round == 0 && with_jacobians) {
        EXPECT_GT(allocations, 0);  // sizing the workspace: the count works
      } else if (round > 0) {
        EXPECT_EQ(allocations, 0)
            << "round " << round << (with_jacobians ? " with" : " without")
            << " Jacobians";
      }
    }
  }
}

// Steering that saturates for a few stages and comes back: the Jacobian's
// chain through the steering increments breaks at every saturated stage.
TEST(MpcProblem, JacobiansMatchCentralDifferencesWithSaturatedSteering) {
  std::string error;
  auto prop = CreatePropagator("ut", PropagatorOptions(), &error);
  ASSERT_TRUE(prop) << error;
  auto risk = CreateRiskMeasure("dr_cvar_bound", RiskOptions(), &error);
  ASSERT_TRUE(risk) << error;
  auto in = MakeInstance(true, true);
  in->stage.previous_input = Input(0.0, 1.19);
  MpcProblem problem(*prop, *risk, Options());
  ASSERT_TRUE(problem.SetStage(in->stage, &error)) << error;
  const int n = problem.NumVariables();
  // Steering 1.21, then 1.22 (saturated) for two stages, then back down and
  // free, never within h of the limit.
  const double steer_steps[5] = {0.02, 0.02, 0.02, -0.03, -0.03};
  Eigen::VectorXd z(n);
  for (int k = 0; k < n / 2; ++k) {
    z[2 * k] = 0.2 * std::sin(k);
    z[2 * k + 1] = k < 5 ? steer_steps[k] : (k % 2 == 0 ? 0.01 : -0.01);
  }
  Eigen::MatrixX2d u;
  problem.Controls(z.data(), &u, nullptr);
  ASSERT_DOUBLE_EQ(u(1, 1), 1.22);  // the case under test
  ASSERT_DOUBLE_EQ(u(2, 1), 1.22);
  ASSERT_LT(u(3, 1), 1.2);
  ExpectJacobiansMatchCentralDifferences(problem, z);
}

INSTANTIATE_TEST_SUITE_P(AllPropagators, MpcProblemTest,
                         ::testing::Values("ut", "linearization",
                                           "montecarlo"));

TEST(MpcProblem, SteeringStaysWithinItsLimitsForAnyDecisionVector) {
  std::string error;
  auto prop = CreatePropagator("ut", PropagatorOptions(), &error);
  auto risk = CreateRiskMeasure("mean", RiskOptions(), &error);
  auto in = MakeInstance(false, false);
  in->stage.previous_input = Input(0, 1.2);
  MpcProblem problem(*prop, *risk, Options());
  ASSERT_TRUE(problem.SetStage(in->stage, &error)) << error;
  std::vector<double> lo(problem.NumVariables()), hi(problem.NumVariables());
  problem.Bounds(lo.data(), hi.data());
  Eigen::VectorXd z(problem.NumVariables());
  for (int i = 0; i < z.size(); ++i) z[i] = hi[i];  // steer up every stage
  Eigen::MatrixX2d u;
  problem.Controls(z.data(), &u, nullptr);
  double prev = 1.2;
  for (int k = 0; k < u.rows(); ++k) {
    EXPECT_LE(std::abs(u(k, 0)), 3.0);
    EXPECT_LE(std::abs(u(k, 1)), 1.22 + 1e-12);
    EXPECT_LE(std::abs(u(k, 1) - prev), 0.05 + 1e-12);
    prev = u(k, 1);
  }
}

TEST(MpcProblem, RejectsAStageWithAWrongReferenceLength) {
  std::string error;
  auto prop = CreatePropagator("ut", PropagatorOptions(), &error);
  auto risk = CreateRiskMeasure("mean", RiskOptions(), &error);
  auto in = MakeInstance(false, false);
  in->stage.reference.pop_back();
  MpcProblem problem(*prop, *risk, Options());
  EXPECT_FALSE(problem.SetStage(in->stage, &error));
  EXPECT_NE(error.find("reference"), std::string::npos);
}

double SolveCost(const std::string& solver_name, const MpcProblem& problem,
                 Eigen::VectorXd* z, SolverSummary* summary) {
  std::string error;
  NlpSolverOptions so;
  so.max_iterations = 200;
  so.max_time_seconds = 20.0;
  so.verbose = getenv("MPC_VERBOSE") != nullptr;
  auto solver = CreateNlpSolver(solver_name, so, &error);
  EXPECT_TRUE(solver) << error;
  z->setZero(problem.NumVariables());
  *summary = solver->Solve(problem, z->data(), nullptr);
  Eigen::VectorXd r(problem.NumResiduals());
  problem.Evaluate(z->data(), r.data(), nullptr, nullptr, nullptr);
  return 0.5 * r.squaredNorm();
}

TEST(MpcProblem, WithoutObstaclesTheSolutionTracksTheReference) {
  std::string error;
  auto prop = CreatePropagator("ut", PropagatorOptions(), &error);
  auto risk = CreateRiskMeasure("mean", RiskOptions(), &error);
  auto in = MakeInstance(false, false);
  MpcProblem problem(*prop, *risk, Options());
  ASSERT_TRUE(problem.SetStage(in->stage, &error)) << error;
  Eigen::VectorXd z;
  SolverSummary s;
  SolveCost("ceres_al", problem, &z, &s);
  const Propagation& p = problem.last_propagation();
  for (int k = 1; k <= kHorizon; ++k) {
    EXPECT_NEAR(p.stages[k].mean[kY], 0.0, 0.05) << k;
    EXPECT_NEAR(p.stages[k].mean[kV], 5.0, 0.05) << k;
  }
}

#ifdef RISKMPC_WITH_IPOPT
TEST(MpcProblem, CeresAlAndIpoptAgreeOnAnInstanceWithAnObstacle) {
  std::string error;
  auto prop = CreatePropagator("ut", PropagatorOptions(), &error);
  auto risk = CreateRiskMeasure("dr_cvar_bound", RiskOptions(), &error);
  auto in = MakeInstance(true, true);
  MpcProblem problem(*prop, *risk, Options());
  ASSERT_TRUE(problem.SetStage(in->stage, &error)) << error;
  Eigen::VectorXd z_al, z_ip, z_pen;
  SolverSummary s_al, s_ip, s_pen;
  const double c_al = SolveCost("ceres_al", problem, &z_al, &s_al);
  const double c_ip = SolveCost("ipopt", problem, &z_ip, &s_ip);
  const double c_pen = SolveCost("ceres_penalty", problem, &z_pen, &s_pen);
  auto violation = [&](const Eigen::VectorXd& z) {
    Eigen::VectorXd c(problem.NumConstraints());
    problem.Evaluate(z.data(), nullptr, nullptr, c.data(), nullptr);
    return std::max(0.0, c.maxCoeff());
  };
  EXPECT_LE(violation(z_al), 1e-4) << s_al.BriefReport();
  EXPECT_LE(violation(z_ip), 1e-4) << s_ip.BriefReport();
  EXPECT_NEAR(c_al, c_ip, 0.01 * c_ip) << s_al.BriefReport() << "\n"
                                       << s_ip.BriefReport();
  // The constraint is active: without it the cost would be lower.
  auto free_in = MakeInstance(false, true);
  MpcProblem free_problem(*prop, *risk, Options());
  ASSERT_TRUE(free_problem.SetStage(free_in->stage, &error));
  Eigen::VectorXd z_free;
  SolverSummary s_free;
  EXPECT_LT(SolveCost("ipopt", free_problem, &z_free, &s_free), 0.9 * c_ip);
  // The penalty solver reports the violation of the point it returns
  // (from a cold start at rho = 1e4 it need not have converged).
  EXPECT_NEAR(s_pen.max_violation, violation(z_pen), 1e-9)
      << s_pen.BriefReport();
  EXPECT_TRUE(std::isfinite(c_pen));
}
#endif

// A multiplier belongs to its constraint's stage. On the next control stage
// (the ego one step on by its first control, the forecasts and the corridor
// one stage on, the plan shifted by one stage, as the controller poses it),
// constraint k of the new problem is constraint k + 1 of the old one; so
// shifting the old constraint values must give the new ones at every stage
// but the last. Two obstacles, with and without the lane rows.
TEST(MpcProblem, ShiftsConstraintValuesAsTheNextStageShiftsItsConstraints) {
  std::string error;
  auto prop = CreatePropagator("ut", PropagatorOptions(), &error);
  ASSERT_TRUE(prop) << error;
  auto risk = CreateRiskMeasure("dr_cvar_bound", RiskOptions(), &error);
  ASSERT_TRUE(risk) << error;
  for (const bool lanes : {true, false}) {
    auto in = MakeInstance(true, false);  // the nominal model: deterministic
    MpcStage& old_stage = in->stage;
    ObstacleForecast second;
    for (int k = 0; k <= kHorizon + 1; ++k) {
      second.means.push_back(ObstacleState(8.0 + 0.3 * k, -1.5, 0, 3.0));
      StateMatrix c = StateMatrix::Zero();
      c(0, 0) = c(1, 1) = 0.01 + 0.003 * k;
      second.covariances.push_back(c);
    }
    old_stage.propagation.obstacles.push_back(second);
    // The forecasts cover one stage more than the horizon, as the next
    // stage needs.
    ObstacleForecast& first = old_stage.propagation.obstacles[0];
    first.means.push_back(ObstacleState(11.0 + 0.1 * (kHorizon + 1), 1, 0, 1));
    first.covariances.push_back(first.covariances.back());

    MpcProblemOptions o = Options();
    o.lane_constraints = lanes;
    MpcProblem old_problem(*prop, *risk, o);
    ASSERT_TRUE(old_problem.SetStage(old_stage, &error)) << error;
    const int K = kHorizon, m = old_problem.NumConstraints();
    ASSERT_EQ(m, 2 * K + (lanes ? 2 * K : 0));
    Eigen::VectorXd z(2 * K);
    for (int k = 0; k < K; ++k) {
      z[2 * k] = 0.3 * std::sin(0.7 * k);            // within the limits
      z[2 * k + 1] = 0.004 * std::cos(0.5 * k + 1);  // no saturation
    }
    Eigen::VectorXd c_old(m);
    ASSERT_TRUE(old_problem.Evaluate(z.data(), nullptr, nullptr, c_old.data(),
                                     nullptr));

    MpcStage next = old_stage;
    next.propagation.x0 = old_problem.last_propagation().stages[1].mean;
    next.previous_input = old_problem.FirstInput(z.data());
    for (ObstacleForecast& f : next.propagation.obstacles) {
      f.means.erase(f.means.begin());
      f.covariances.erase(f.covariances.begin());
    }
    next.reference.erase(next.reference.begin());
    next.reference.push_back(EgoState(0.5 * (K + 1), 0, 0, 5.0));
    next.lane_centres.erase(next.lane_centres.begin());
    next.lane_centres.push_back(Eigen::Vector2d(0.5 * (K + 1), 0));
    next.lane_normals.erase(next.lane_normals.begin());
    next.lane_normals.push_back(Eigen::Vector2d(0, 1));
    MpcProblem new_problem(*prop, *risk, o);
    ASSERT_TRUE(new_problem.SetStage(next, &error)) << error;
    Eigen::VectorXd z_next(2 * K);
    z_next << z.tail(2 * K - 2), z.tail(2);
    Eigen::VectorXd c_new(m);
    ASSERT_TRUE(new_problem.Evaluate(z_next.data(), nullptr, nullptr,
                                     c_new.data(), nullptr));

    Eigen::VectorXd shifted = c_old;
    old_problem.ShiftConstraintValues(&shifted);
    // Row i's stage: risk rows are stage-major, two obstacles per stage,
    // then the lane rows, two per stage.
    auto stage_of = [&](int i) { return i < 2 * K ? i / 2 : (i - 2 * K) / 2; };
    double unshifted_gap = 0.0;
    for (int i = 0; i < m; ++i) {
      if (stage_of(i) == K - 1) {
        EXPECT_EQ(shifted[i], c_old[i]) << i;  // the last stage keeps its own
        continue;
      }
      EXPECT_NEAR(shifted[i], c_new[i], 1e-9 * (1.0 + std::abs(c_new[i])))
          << "row " << i << (lanes ? " with" : " without") << " lane rows";
      unshifted_gap = std::max(unshifted_gap, std::abs(c_old[i] - c_new[i]));
    }
    // The values differ from stage to stage, so the identity would fail.
    EXPECT_GT(unshifted_gap, 0.1);
    // Values of another size are not the constraints': left alone.
    Eigen::VectorXd other = Eigen::VectorXd::LinSpaced(m - 1, 0.0, 1.0);
    const Eigen::VectorXd before = other;
    old_problem.ShiftConstraintValues(&other);
    EXPECT_EQ(other, before);
  }
}

TEST(MpcProblem, WarmStartFromTheShiftedSolutionLowersIterations) {
  std::string error;
  auto prop = CreatePropagator("ut", PropagatorOptions(), &error);
  auto risk = CreateRiskMeasure("dr_cvar_bound", RiskOptions(), &error);
  auto in = MakeInstance(true, true);
  MpcProblem problem(*prop, *risk, Options());
  ASSERT_TRUE(problem.SetStage(in->stage, &error)) << error;
  NlpSolverOptions so;
  so.max_iterations = 200;
  so.max_time_seconds = 20.0;
  auto solver = CreateNlpSolver("ceres_al", so, &error);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(problem.NumVariables());
  SolverWarmStart warm;
  const SolverSummary cold = solver->Solve(problem, z.data(), &warm);
  const SolverSummary hot = solver->Solve(problem, z.data(), &warm);
  EXPECT_LT(hot.iterations, cold.iterations) << cold.BriefReport() << "\n"
                                             << hot.BriefReport();
}

}  // namespace
}  // namespace riskmpc
