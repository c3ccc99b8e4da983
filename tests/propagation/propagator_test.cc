#include "riskmpc/propagation/propagator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "riskmpc/core/kinematic_bicycle.h"
#include "riskmpc/core/safety_loss.h"
#include "riskmpc/propagation/unscented_transform.h"
#include "test_models.h"

namespace riskmpc {
namespace {

using testing_models::LinearDynamics;
using testing_models::LinearLoss;
using testing_models::LinearResidual;
using testing_models::LinearTransition;
using testing_models::Mat46;

std::unique_ptr<Propagator> Create(const std::string& name,
                                   int particles = 200) {
  PropagatorOptions options;
  options.mc_particles = particles;
  std::string error;
  auto p = CreatePropagator(name, options, &error);
  EXPECT_NE(p, nullptr) << error;
  return p;
}

// A linear-Gaussian ego and obstacle with a linear loss: every moment has a
// closed form.
struct LinearCase {
  Mat46 ab, g;
  Eigen::Vector4d c, q;
  Eigen::Matrix4d f;
  Eigen::Vector4d b, qo;
  Eigen::Matrix<double, 8, 1> a;
  std::unique_ptr<LinearDynamics> nominal;
  std::unique_ptr<LinearResidual> residual;
  std::unique_ptr<LinearTransition> transition;
  std::unique_ptr<LinearLoss> loss;
  Eigen::MatrixX2d controls;
  PropagationProblem problem;

  LinearCase(double residual_var_slope = 0.0, double transition_var_slope = 0.0,
             int horizon = 5) {
    ab << 1.0, 0.0, 0.1, 0.0, 0.0, 0.0,  //
        0.0, 1.0, 0.0, 0.1, 0.0, 0.0,    //
        0.0, 0.0, 0.95, 0.05, 0.1, 0.0,  //
        0.0, 0.0, -0.05, 1.0, 0.0, 0.1;
    g.setZero();
    g(0, 1) = 0.02;
    g(1, 2) = -0.03;
    g(3, 4) = 0.01;
    c << 0.01, -0.02, 0.0, 0.03;
    q << 1e-2, 2e-2, 5e-3, 1e-2;
    f << 1.0, 0.0, 0.1, 0.0,  //
        0.0, 1.0, 0.0, 0.1,   //
        0.0, 0.0, 0.9, -0.2,  //
        0.0, 0.0, 0.2, 0.9;
    b << 0.1, 0.0, 0.0, 0.0;
    qo << 2e-2, 1e-2, 4e-3, 4e-3;
    a << 1.0, -0.5, 0.2, 0.0, -1.0, 0.5, 0.0, 0.3;
    nominal = std::make_unique<LinearDynamics>(ab);
    residual = std::make_unique<LinearResidual>(g, c, q, residual_var_slope);
    transition =
        std::make_unique<LinearTransition>(f, b, qo, transition_var_slope);
    loss = std::make_unique<LinearLoss>(a, 0.7);
    controls.resize(horizon, 2);
    for (int k = 0; k < horizon; ++k) {
      controls(k, 0) = 0.5 * std::sin(0.7 * k);
      controls(k, 1) = -0.3 + 0.1 * k;
    }
    problem.nominal = nominal.get();
    problem.residual = residual.get();
    problem.loss = loss.get();
    problem.x0 << 1.0, 2.0, 0.3, -1.0;
    problem.horizon = horizon;
  }

  // Closed-form ego moments with the residual variance taken at the mean.
  void EgoTruth(std::vector<EgoState>* m, std::vector<StateMatrix>* p,
                double slope) const {
    const Mat46 ftot = ab + g;
    m->assign(1, problem.x0);
    p->assign(1, StateMatrix::Zero());
    for (int k = 0; k < problem.horizon; ++k) {
      Eigen::Matrix<double, 6, 1> xu;
      xu << m->back(), controls.row(k).transpose();
      const EgoState next = ftot * xu + c;
      const Eigen::Matrix4d fx = ftot.leftCols<4>();
      StateMatrix cov = fx * p->back() * fx.transpose();
      for (int i = 0; i < 4; ++i) {
        cov(i, i) += q[i] * (1.0 + slope * m->back()[0] * m->back()[0]);
      }
      m->push_back(next);
      p->push_back(cov);
    }
  }

  void ObstacleTruth(const ObstacleState& xi0, int horizon,
                     std::vector<ObstacleState>* m, std::vector<StateMatrix>* p,
                     double slope) const {
    m->assign(1, xi0);
    p->assign(1, StateMatrix::Zero());
    for (int k = 0; k < horizon; ++k) {
      StateMatrix cov = f * p->back() * f.transpose();
      for (int i = 0; i < 4; ++i) {
        cov(i, i) += qo[i] * (1.0 + slope * m->back()[0] * m->back()[0]);
      }
      m->push_back(f * m->back() + b);
      p->push_back(cov);
    }
  }
};

// Tolerances: exact plugins to round-off; Monte Carlo to five standard
// errors of the estimate.
struct Tolerance {
  bool statistical = false;
  int n = 1;
  double Mean(double var) const {
    return statistical ? 5.0 * std::sqrt(var / n) + 1e-12 : 1e-10;
  }
  double Cov(double vaa, double vbb, double vab) const {
    return statistical ? 5.0 * std::sqrt((vaa * vbb + vab * vab) / n) + 1e-12
                       : 1e-10;
  }
};

class PropagatorConformance : public ::testing::TestWithParam<std::string> {
 protected:
  bool IsMonteCarlo() const { return GetParam() == "montecarlo"; }
};

TEST_P(PropagatorConformance, IsRegisteredUnderItsName) {
  auto p = Create(GetParam());
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->name(), GetParam());
}

TEST_P(PropagatorConformance, GivesExactMomentsForLinearGaussianDynamics) {
  const int particles = 20000;
  auto prop = Create(GetParam(), particles);
  LinearCase lc;
  const ObstacleState xi0(4.0, -1.0, 0.2, 2.0);
  ObstacleForecast fc;
  std::string error;
  ASSERT_TRUE(prop->ForecastObstacle(*lc.transition, xi0, lc.problem.horizon,
                                     &fc, &error))
      << error;
  lc.problem.obstacles.push_back(fc);
  Propagation out;
  ASSERT_TRUE(prop->Propagate(lc.problem, lc.controls, false, &out, &error))
      << error;
  std::vector<EgoState> m;
  std::vector<StateMatrix> p;
  lc.EgoTruth(&m, &p, 0.0);
  std::vector<ObstacleState> om;
  std::vector<StateMatrix> op;
  lc.ObstacleTruth(xi0, lc.problem.horizon, &om, &op, 0.0);
  Tolerance tol{IsMonteCarlo(), particles};
  ASSERT_EQ(out.stages.size(), 6u);
  for (int k = 0; k <= lc.problem.horizon; ++k) {
    const StagePrediction& st = out.stages[k];
    for (int a = 0; a < 4; ++a) {
      EXPECT_NEAR(st.mean[a], m[k][a], tol.Mean(p[k](a, a)))
          << "stage " << k << " mean " << a;
      EXPECT_NEAR(fc.means[k][a], om[k][a], tol.Mean(op[k](a, a)))
          << "stage " << k << " obstacle mean " << a;
      for (int b = 0; b < 4; ++b) {
        EXPECT_NEAR(st.covariance(a, b), p[k](a, b),
                    tol.Cov(p[k](a, a), p[k](b, b), p[k](a, b)))
            << "stage " << k << " cov " << a << "," << b;
        EXPECT_NEAR(fc.covariances[k](a, b), op[k](a, b),
                    tol.Cov(op[k](a, a), op[k](b, b), op[k](a, b)))
            << "stage " << k << " obstacle cov " << a << "," << b;
      }
    }
    // Linear loss: l = a^T z + b with z ~ N([m, om], diag(p, op)).
    const LossSamples& ls = st.losses[0];
    ASSERT_TRUE(ls.IsValid(&error)) << error;
    const double mean =
        lc.a.head<4>().dot(m[k]) + lc.a.tail<4>().dot(om[k]) + 0.7;
    const double var = lc.a.head<4>().dot(p[k] * lc.a.head<4>()) +
                       lc.a.tail<4>().dot(op[k] * lc.a.tail<4>());
    EXPECT_NEAR(ls.Mean(), mean, tol.Mean(var) + 1e-9) << "stage " << k;
    EXPECT_NEAR(
        ls.Variance(), var,
        (tol.statistical ? 5.0 * var * std::sqrt(2.0 / particles) : 1e-9) +
            1e-12)
        << "stage " << k;
  }
}

// Reference-code defect 3: each obstacle sigma point moves through the
// transition itself, so the covariance of stage k carries into stage k + 1
// (with mean + g(sigma) it would restart from the noise alone), and the
// rotation in F must keep its orientation (a lower factor).
TEST_P(PropagatorConformance, CarriesTheObstacleCovarianceFromStepToStep) {
  const int particles = 20000;
  auto prop = Create(GetParam(), particles);
  LinearCase lc;
  const int horizon = 12;
  ObstacleForecast fc;
  std::string error;
  const ObstacleState xi0(0.0, 0.0, 1.0, 2.0);
  ASSERT_TRUE(
      prop->ForecastObstacle(*lc.transition, xi0, horizon, &fc, &error));
  std::vector<ObstacleState> om;
  std::vector<StateMatrix> op;
  lc.ObstacleTruth(xi0, horizon, &om, &op, 0.0);
  Tolerance tol{IsMonteCarlo(), particles};
  ASSERT_EQ(fc.horizon(), horizon);
  for (int k = 1; k <= horizon; ++k) {
    // The variance grows well beyond one step's noise.
    EXPECT_GT(fc.covariances[k](0, 0), fc.covariances[k - 1](0, 0));
    for (int a = 0; a < 4; ++a) {
      for (int b = 0; b < 4; ++b) {
        EXPECT_NEAR(fc.covariances[k](a, b), op[k](a, b),
                    tol.Cov(op[k](a, a), op[k](b, b), op[k](a, b)))
            << "stage " << k << " (" << a << "," << b << ")";
      }
    }
  }
  EXPECT_GT(op[horizon](0, 0), 5.0 * lc.qo[0]);
}

// The bicycle with an RBF-sum residual and one obstacle: every sensitivity
// the solvers use against central differences of Propagate.
class NonlinearCase {
 public:
  explicit NonlinearCase(const Propagator& prop, int horizon = 6)
      : residual_(testing_models::MakeBicycleResidual(20, 3)), loss_(5.0) {
    problem.nominal = &nominal_;
    problem.residual = &residual_;
    problem.loss = &loss_;
    problem.x0 << 0.0, 0.2, 0.05, 5.0;
    problem.horizon = horizon;
    controls.resize(horizon, 2);
    for (int k = 0; k < horizon; ++k) {
      controls(k, 0) = 0.3 * std::sin(0.5 * k);
      controls(k, 1) = 0.05 * std::cos(0.3 * k);
    }
    ObstacleForecast fc;
    std::string error;
    EXPECT_TRUE(prop.ForecastObstacle(
        transition_, ObstacleState(6.0, 1.0, 0.1, 3.0), horizon, &fc, &error))
        << error;
    problem.obstacles.push_back(fc);
  }
  PropagationProblem problem;
  Eigen::MatrixX2d controls;

 private:
  KinematicBicycleModel nominal_;
  testing_models::RbfSumResidual residual_;
  testing_models::ConstantVelocityTransition transition_;
  SafetyLoss loss_;
};

void ExpectSensitivitiesMatchCentralDifferences(const Propagator* prop) {
  NonlinearCase nc(*prop);
  const int K = nc.problem.horizon;
  Propagation out, plus, minus;
  std::string error;
  ASSERT_TRUE(prop->Propagate(nc.problem, nc.controls, true, &out, &error))
      << error;
  const double h = 1e-5;
  for (int col = 0; col < 2 * K; ++col) {
    Eigen::MatrixX2d up = nc.controls, dn = nc.controls;
    up(col / 2, col % 2) += h;
    dn(col / 2, col % 2) -= h;
    ASSERT_TRUE(prop->Propagate(nc.problem, up, false, &plus, &error));
    ASSERT_TRUE(prop->Propagate(nc.problem, dn, false, &minus, &error));
    for (int k = 0; k <= K; ++k) {
      const StagePrediction& st = out.stages[k];
      ASSERT_EQ(st.mean_jacobian.rows(), 4);
      ASSERT_EQ(st.mean_jacobian.cols(), 2 * K);
      for (int r = 0; r < 4; ++r) {
        const double cd =
            (plus.stages[k].mean[r] - minus.stages[k].mean[r]) / (2 * h);
        EXPECT_NEAR(st.mean_jacobian(r, col), cd, 1e-6 + 1e-5 * std::abs(cd))
            << "stage " << k << " mean " << r << " control " << col;
      }
      ASSERT_EQ(st.covariance_jacobian.rows(), 16);
      for (int e = 0; e < 16; ++e) {
        const double cd = (plus.stages[k].covariance(e % 4, e / 4) -
                           minus.stages[k].covariance(e % 4, e / 4)) /
                          (2 * h);
        EXPECT_NEAR(st.covariance_jacobian(e, col), cd,
                    1e-8 + 1e-5 * std::abs(cd))
            << "stage " << k << " vec cov " << e << " control " << col;
      }
      const LossSamples& ls = st.losses[0];
      ASSERT_EQ(st.loss_jacobians[0].rows(), ls.size());
      for (int i = 0; i < ls.size(); ++i) {
        const double cd = (plus.stages[k].losses[0].values[i] -
                           minus.stages[k].losses[0].values[i]) /
                          (2 * h);
        EXPECT_NEAR(st.loss_jacobians[0](i, col), cd,
                    1e-6 + 1e-5 * std::abs(cd))
            << "stage " << k << " loss sample " << i << " control " << col;
      }
    }
  }
}

TEST_P(PropagatorConformance, SensitivitiesMatchCentralDifferences) {
  auto prop = Create(GetParam(), 40);
  ExpectSensitivitiesMatchCentralDifferences(prop.get());
}

TEST_P(PropagatorConformance, ValuesDoNotDependOnRequestingSensitivities) {
  auto prop = Create(GetParam(), 40);
  NonlinearCase nc(*prop);
  Propagation a, b;
  std::string error;
  ASSERT_TRUE(prop->Propagate(nc.problem, nc.controls, true, &a, &error));
  ASSERT_TRUE(prop->Propagate(nc.problem, nc.controls, false, &b, &error));
  // Reusing the output gives the same numbers again (common random numbers
  // for Monte Carlo).
  ASSERT_TRUE(prop->Propagate(nc.problem, nc.controls, false, &b, &error));
  for (size_t k = 0; k < a.stages.size(); ++k) {
    EXPECT_LT((a.stages[k].mean - b.stages[k].mean).norm(), 1e-12);
    EXPECT_LT((a.stages[k].covariance - b.stages[k].covariance).norm(), 1e-12);
    EXPECT_LT(
        (a.stages[k].losses[0].values - b.stages[k].losses[0].values).norm(),
        1e-10);
    EXPECT_TRUE(b.stages[k].loss_jacobians.empty());
  }
}

TEST_P(PropagatorConformance, KeepsAZeroCovarianceWithoutLearnedResidual) {
  auto prop = Create(GetParam(), 30);
  NonlinearCase nc(*prop);
  nc.problem.residual = nullptr;
  Propagation out;
  std::string error;
  ASSERT_TRUE(prop->Propagate(nc.problem, nc.controls, true, &out, &error))
      << error;
  KinematicBicycleModel f;
  EgoState x = nc.problem.x0;
  for (size_t k = 0; k < out.stages.size(); ++k) {
    const StagePrediction& st = out.stages[k];
    EXPECT_TRUE(st.covariance.isZero(0.0)) << "stage " << k;
    EXPECT_TRUE(st.covariance_jacobian.isZero(0.0)) << "stage " << k;
    EXPECT_TRUE(st.mean_jacobian.allFinite());
    EXPECT_TRUE(st.loss_jacobians[0].allFinite());
    EXPECT_LT((st.mean - x).norm(), 1e-12) << "stage " << k;
    if (k + 1 < out.stages.size()) {
      double xu[6] = {
          x[0], x[1], x[2], x[3], nc.controls(k, 0), nc.controls(k, 1)};
      f.Evaluate(xu, x.data(), nullptr);
    }
  }
  // The deterministic mean still depends on the controls.
  EXPECT_GT(out.stages.back().mean_jacobian.norm(), 0.1);
}

TEST_P(PropagatorConformance, RejectsBadInputNamingTheField) {
  auto prop = Create(GetParam());
  NonlinearCase nc(*prop);
  Propagation out;
  std::string error;
  PropagationProblem bad = nc.problem;
  bad.nominal = nullptr;
  EXPECT_FALSE(prop->Propagate(bad, nc.controls, true, &out, &error));
  EXPECT_NE(error.find("nominal"), std::string::npos) << error;
  bad = nc.problem;
  bad.x0[2] = std::nan("");
  EXPECT_FALSE(prop->Propagate(bad, nc.controls, true, &out, &error));
  EXPECT_NE(error.find("x0"), std::string::npos) << error;
  bad = nc.problem;
  bad.horizon = 9;
  EXPECT_FALSE(prop->Propagate(bad, nc.controls, true, &out, &error));
  EXPECT_NE(error.find("horizon 9"), std::string::npos) << error;
  bad = nc.problem;
  bad.obstacles[0].means.resize(3);
  EXPECT_FALSE(prop->Propagate(bad, nc.controls, false, &out, &error));
  EXPECT_NE(error.find("obstacles[0]"), std::string::npos) << error;
  bad = nc.problem;
  bad.loss = nullptr;
  EXPECT_FALSE(prop->Propagate(bad, nc.controls, false, &out, &error));
  EXPECT_NE(error.find("loss"), std::string::npos) << error;
  ObstacleForecast fc;
  testing_models::RbfSumResidual six_d = testing_models::MakeBicycleResidual(5);
  EXPECT_FALSE(
      prop->ForecastObstacle(six_d, ObstacleState::Zero(), 5, &fc, &error));
  EXPECT_NE(error.find("4 -> 4"), std::string::npos) << error;
}

// An obstacle that moves 0.1 m per step along x with no uncertainty, and
// whose model breaks once x exceeds 0.25 (from stage 3 on): by failing, or
// by returning a NaN.
class BreakingTransition final : public StochasticModel {
 public:
  explicit BreakingTransition(bool fail) : fail_(fail) {}
  int NumInputs() const override { return 4; }
  int NumOutputs() const override { return 4; }
  bool Predict(const double* x, double* mean, double* variance,
               double* mean_jacobian,
               double* variance_jacobian) const override {
    const bool broken = x[0] > 0.25;
    if (broken && fail_) return false;
    for (int i = 0; i < 4; ++i) {
      if (mean) mean[i] = x[i] + (i == 0 ? 0.1 : 0.0);
      if (variance) variance[i] = 0.0;
    }
    if (broken && mean) mean[1] = std::nan("");
    for (int i = 0; i < 16; ++i) {
      if (mean_jacobian) mean_jacobian[i] = i % 5 == 0 ? 1.0 : 0.0;
      if (variance_jacobian) variance_jacobian[i] = 0.0;
    }
    return true;
  }

 private:
  bool fail_;
};

TEST_P(PropagatorConformance,
       ReportsTheStageAtWhichTheObstacleForecastBreaksDown) {
  auto prop = Create(GetParam());
  std::string error;
  ObstacleForecast fc;
  EXPECT_FALSE(prop->ForecastObstacle(BreakingTransition(true),
                                      ObstacleState::Zero(), 8, &fc, &error));
  EXPECT_NE(error.find("obstacle transition failed at stage 3"),
            std::string::npos)
      << error;
  error.clear();
  EXPECT_FALSE(prop->ForecastObstacle(BreakingTransition(false),
                                      ObstacleState::Zero(), 8, &fc, &error));
  EXPECT_NE(error.find("non-finite obstacle forecast at stage 4"),
            std::string::npos)
      << error;
  // Before the model breaks, the forecast is the certain path.
  ASSERT_TRUE(prop->ForecastObstacle(BreakingTransition(true),
                                     ObstacleState::Zero(), 3, &fc, &error))
      << error;
  for (int k = 0; k <= 3; ++k) {
    EXPECT_NEAR(fc.means[k](0), 0.1 * k, 1e-12) << "stage " << k;
    EXPECT_NEAR(fc.covariances[k].norm(), 0.0, 1e-12) << "stage " << k;
  }
}

INSTANTIATE_TEST_SUITE_P(Registered, PropagatorConformance,
                         ::testing::ValuesIn(PropagatorNames()),
                         [](const ::testing::TestParamInfo<std::string>& i) {
                           return i.param;
                         });

TEST(PropagatorRegistry, ListsTheBuiltInsAndRejectsUnknownNames) {
  const std::vector<std::string> names = PropagatorNames();
  for (const char* n : {"linearization", "montecarlo", "ut"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  }
  std::string error;
  EXPECT_EQ(CreatePropagator("ukf", PropagatorOptions(), &error), nullptr);
  EXPECT_NE(error.find("ukf"), std::string::npos);
}

TEST(PropagatorOptions, RejectsInvalidValuesNamingTheField) {
  std::string error;
  PropagatorOptions o;
  o.ut_alpha = -2.0;
  EXPECT_EQ(CreatePropagator("ut", o, &error), nullptr);
  EXPECT_NE(error.find("ut_alpha"), std::string::npos) << error;
  o = PropagatorOptions();
  o.ut_point_set = "symmetric";
  o.ut_lambda = -6.0;  // fine for n = 8, not for n = 4
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("n = 4"), std::string::npos) << error;
  o = PropagatorOptions();
  o.mc_particles = 1;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("mc_particles"), std::string::npos) << error;
}

// Reference-code defect 3 (ego and obstacle): the learned variance enters
// eq. (8) at the mean mu_k, not at a sigma point. With linear means and a
// variance that depends on the state the moments stay closed-form.
TEST(MomentPropagators, TakeTheLearnedVarianceAtTheMean) {
  for (const char* name : {"ut", "linearization"}) {
    auto prop = Create(name);
    LinearCase lc(/*residual_var_slope=*/0.5, /*transition_var_slope=*/0.3);
    const ObstacleState xi0(2.0, -1.0, 0.2, 2.0);
    ObstacleForecast fc;
    std::string error;
    ASSERT_TRUE(prop->ForecastObstacle(*lc.transition, xi0, lc.problem.horizon,
                                       &fc, &error));
    Propagation out;
    ASSERT_TRUE(prop->Propagate(lc.problem, lc.controls, false, &out, &error));
    std::vector<EgoState> m;
    std::vector<StateMatrix> p;
    lc.EgoTruth(&m, &p, 0.5);
    std::vector<ObstacleState> om;
    std::vector<StateMatrix> op;
    lc.ObstacleTruth(xi0, lc.problem.horizon, &om, &op, 0.3);
    for (int k = 0; k <= lc.problem.horizon; ++k) {
      EXPECT_LT((out.stages[k].covariance - p[k]).norm(),
                1e-10 * (1 + p[k].norm()))
          << name << " stage " << k;
      EXPECT_LT((fc.covariances[k] - op[k]).norm(), 1e-10 * (1 + op[k].norm()))
          << name << " stage " << k;
    }
  }
}

// Reference-code defect 4, in the propagator: the joint loss points use the
// n = 8 weights of the chosen set, the centre covariance weight included.
TEST(UnscentedPropagator, LossSamplesCarryTheJointStateWeights) {
  PropagatorOptions o;
  o.ut_alpha = 0.5;
  o.ut_kappa = 1.0;
  std::string error;
  auto prop = CreatePropagator("ut", o, &error);
  ASSERT_NE(prop, nullptr) << error;
  LinearCase lc;
  ObstacleForecast fc;
  ASSERT_TRUE(prop->ForecastObstacle(*lc.transition, ObstacleState::Zero(),
                                     lc.problem.horizon, &fc, &error));
  lc.problem.obstacles.push_back(fc);
  Propagation out;
  ASSERT_TRUE(prop->Propagate(lc.problem, lc.controls, false, &out, &error));
  UnscentedTransform::Options uo;
  uo.alpha = 0.5;
  uo.kappa = 1.0;
  UnscentedTransform ut8;
  ASSERT_TRUE(UnscentedTransform::Create(8, uo, &ut8, &error));
  const LossSamples& ls = out.stages[3].losses[0];
  ASSERT_EQ(ls.size(), 17);
  EXPECT_EQ(ls.center, 0);
  EXPECT_LT((ls.mean_weights - ut8.mean_weights()).norm(), 1e-15);
  EXPECT_LT((ls.cov_weights - ut8.cov_weights()).norm(), 1e-15);
  EXPECT_NEAR(ls.mean_weights.sum(), 1.0, 1e-14);
  // The centre sample is the loss at the two means.
  const double l0 = lc.a.head<4>().dot(out.stages[3].mean) +
                    lc.a.tail<4>().dot(fc.means[3]) + 0.7;
  EXPECT_NEAR(ls.values[0], l0, 1e-12);
}

}  // namespace
}  // namespace riskmpc

namespace riskmpc {
namespace {

// The polar-to-Cartesian case through the propagators themselves: stage 0
// (u = [0, 0]) holds the state and adds the noise r ~ N(1, 0.02^2),
// theta ~ N(pi/2, (15 deg)^2); stage 1 (u = [1, 0]) maps [r, theta] to
// [r cos theta, r sin theta] without noise.
class PolarSwitch final : public DifferentiableModel {
 public:
  int NumInputs() const override { return 6; }
  int NumOutputs() const override { return 4; }
  bool Evaluate(const double* xu, double* y, double* jac) const override {
    const double s = xu[4], r = xu[0], t = xu[1];
    const double px = r * std::cos(t), py = r * std::sin(t);
    y[0] = (1 - s) * r + s * px;
    y[1] = (1 - s) * t + s * py;
    y[2] = (1 - s) * xu[2];
    y[3] = (1 - s) * xu[3];
    if (jac) {
      Eigen::Map<Mat46> J(jac);
      J.setZero();
      J(0, 0) = (1 - s) + s * std::cos(t);
      J(0, 1) = -s * py;
      J(1, 0) = s * std::sin(t);
      J(1, 1) = (1 - s) + s * px;
      J(2, 2) = J(3, 3) = 1 - s;
      J(0, 4) = px - r;
      J(1, 4) = py - t;
      J(2, 4) = -xu[2];
      J(3, 4) = -xu[3];
    }
    return true;
  }
};

class PolarNoise final : public StochasticModel {
 public:
  explicit PolarNoise(const Eigen::Vector2d& var) : var_(var) {}
  int NumInputs() const override { return 6; }
  int NumOutputs() const override { return 4; }
  bool Predict(const double* xu, double* mean, double* var, double* mj,
               double* vj) const override {
    const double on = 1.0 - xu[4];
    for (int i = 0; i < 4; ++i) {
      if (mean) mean[i] = 0.0;
      if (var) var[i] = i < 2 ? on * var_[i] : 0.0;
    }
    if (mj) Eigen::Map<Mat46>{mj}.setZero();
    if (vj) {
      Eigen::Map<Mat46> V(vj);
      V.setZero();
      V(0, 4) = -var_[0];
      V(1, 4) = -var_[1];
    }
    return true;
  }

 private:
  Eigen::Vector2d var_;
};

TEST(MomentPropagators, UnscentedBeatsLinearizationOnPolarToCartesian) {
  const Eigen::Vector2d var(0.02 * 0.02, std::pow(15.0 * M_PI / 180.0, 2));
  const testing_models::PolarMoments truth = testing_models::PolarMonteCarlo(
      Eigen::Vector2d(1.0, M_PI / 2), var.asDiagonal(), 1000000);
  PolarSwitch f;
  PolarNoise g(var);
  PropagationProblem problem;
  problem.nominal = &f;
  problem.residual = &g;
  problem.x0 << 1.0, M_PI / 2, 0.0, 0.0;
  problem.horizon = 2;
  Eigen::MatrixX2d controls(2, 2);
  controls << 0.0, 0.0, 1.0, 0.0;
  double mean_err[2], cov_err[2];
  const char* names[] = {"ut", "linearization"};
  for (int i = 0; i < 2; ++i) {
    auto prop = Create(names[i]);
    Propagation out;
    std::string error;
    ASSERT_TRUE(prop->Propagate(problem, controls, true, &out, &error))
        << error;
    const StagePrediction& st = out.stages[2];
    mean_err[i] = (st.mean.head<2>() - truth.mean).norm();
    cov_err[i] = (st.covariance.topLeftCorner<2, 2>() - truth.cov).norm();
    EXPECT_TRUE(st.mean_jacobian.allFinite());
    EXPECT_TRUE(st.covariance_jacobian.allFinite());
  }
  EXPECT_LT(mean_err[0], 0.1 * mean_err[1]);
  EXPECT_LT(cov_err[0], cov_err[1]);
}

}  // namespace
}  // namespace riskmpc

namespace riskmpc {
namespace {

TEST(MonteCarloPropagator, FixesItsRandomNumbersByTheSeed) {
  PropagatorOptions o;
  o.mc_particles = 100;
  std::string error;
  auto a = CreatePropagator("montecarlo", o, &error);
  auto b = CreatePropagator("montecarlo", o, &error);
  o.mc_seed = 2;
  auto c = CreatePropagator("montecarlo", o, &error);
  NonlinearCase nc(*a);
  Propagation pa, pb, pc;
  ASSERT_TRUE(a->Propagate(nc.problem, nc.controls, false, &pa, &error));
  ASSERT_TRUE(b->Propagate(nc.problem, nc.controls, false, &pb, &error));
  ASSERT_TRUE(c->Propagate(nc.problem, nc.controls, false, &pc, &error));
  const int K = nc.problem.horizon;
  EXPECT_EQ(pa.stages[K].mean, pb.stages[K].mean);
  EXPECT_EQ(pa.stages[K].losses[0].values, pb.stages[K].losses[0].values);
  EXPECT_GT((pa.stages[K].mean - pc.stages[K].mean).norm(), 1e-8);
  // Different seeds, same distribution: the two sample means agree within
  // five standard errors of their difference.
  const double sd = std::sqrt(pa.stages[K].covariance(0, 0));
  EXPECT_NEAR(pa.stages[K].mean[0], pc.stages[K].mean[0],
              5.0 * std::sqrt(2.0 / 100.0) * sd);
}

}  // namespace
}  // namespace riskmpc

namespace riskmpc {
namespace {

TEST(UnscentedPropagator,
     SensitivitiesMatchCentralDifferencesForEveryPointSet) {
  struct Case {
    const char* set;
    double alpha;
  };
  for (const Case& c :
       {Case{"scaled", 1e-2}, Case{"symmetric", 1.0}, Case{"cubature", 1.0}}) {
    SCOPED_TRACE(std::string(c.set) + " alpha " + std::to_string(c.alpha));
    PropagatorOptions o;
    o.ut_point_set = c.set;
    o.ut_alpha = c.alpha;
    std::string error;
    auto prop = CreatePropagator("ut", o, &error);
    ASSERT_NE(prop, nullptr) << error;
    ExpectSensitivitiesMatchCentralDifferences(prop.get());
  }
}

}  // namespace
}  // namespace riskmpc
