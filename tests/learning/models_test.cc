#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "riskmpc/core/kinematic_bicycle.h"
#include "riskmpc/learning/feature_map.h"
#include "riskmpc/learning/gp_dataset.h"
#include "riskmpc/learning/gp_residual_model.h"
#include "riskmpc/learning/gp_transition_model.h"
#include "riskmpc/learning/mean_variance_model.h"
#include "test_util.h"

namespace riskmpc {
namespace {

using testing::CentralDifference;

// ---- Feature maps: every registered one is differentiable as claimed.

TEST(FeatureMap, EveryBuiltinJacobianMatchesCentralDifferences) {
  for (const std::string& name : FeatureMapNames()) {
    SCOPED_TRACE(name);
    FeatureMap::Options options;
    options.indices = {0, 2};  // for "select"
    std::string error;
    auto map = CreateFeatureMap(name, options, &error);
    ASSERT_NE(map, nullptr) << error;
    const int n = map->NumInputs(), m = map->NumOutputs();
    std::vector<double> x(n), f(m), jac(m * n);
    for (int i = 0; i < n; ++i) x[i] = 0.3 + 0.7 * i;
    ASSERT_TRUE(map->Evaluate(x.data(), f.data(), jac.data()));
    const auto fd = CentralDifference(
        [&](const double* in, double* out) { map->Evaluate(in, out, nullptr); },
        x.data(), m, n);
    for (int i = 0; i < m * n; ++i) EXPECT_NEAR(jac[i], fd[i], 1e-8);
  }
}

TEST(FeatureMap, HeadingTrigFeaturesAreWhatTheNameSays) {
  auto map = CreateFeatureMap("ego_heading_trig", {}, nullptr);
  ASSERT_NE(map, nullptr);
  const double xu[6] = {10, 20, 0.4, 5, 0.3, -0.1};
  double f[5];
  ASSERT_TRUE(map->Evaluate(xu, f, nullptr));
  EXPECT_DOUBLE_EQ(f[0], std::cos(0.4));
  EXPECT_DOUBLE_EQ(f[1], std::sin(0.4));
  EXPECT_EQ(f[2], 5);
  EXPECT_EQ(f[3], 0.3);
  EXPECT_EQ(f[4], -0.1);
}

TEST(FeatureMap, UnknownNameListsTheKnownOnes) {
  std::string error;
  EXPECT_EQ(CreateFeatureMap("nope", {}, &error), nullptr);
  EXPECT_NE(error.find("nope"), std::string::npos);
  EXPECT_NE(error.find("ego_position_free"), std::string::npos) << error;
}

TEST(FeatureMap, SelectRejectsAnIndexOutOfRange) {
  FeatureMap::Options options;
  options.input_dim = 4;
  options.indices = {0, 7};
  std::string error;
  EXPECT_EQ(CreateFeatureMap("select", options, &error), nullptr);
  EXPECT_NE(error.find("indices[1] = 7"), std::string::npos) << error;
}

// ---- A mismatched plant: the true car is shorter and has drag.

struct TruePlant {
  KinematicBicycle car{KinematicBicycleParams{0.1, 3.8}};
  EgoState Step(const EgoState& x, const Input& u) const {
    EgoState next;
    car(x.data(), u.data(), next.data());
    next(kV) -= 0.1 * 0.05 * x(kV) * x(kV) / 5.0;  // quadratic drag
    return next;
  }
};

void DriveTrajectory(int steps, unsigned seed, std::vector<EgoState>* states,
                     std::vector<Input>* inputs) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  TruePlant plant;
  EgoState x(0.0, 0.0, 0.0, 5.0);
  states->assign(1, x);
  inputs->clear();
  for (int t = 0; t < steps; ++t) {
    Input u(0.5 * std::sin(0.13 * t) + 0.2 * n(rng),
            0.15 * std::sin(0.07 * t) + 0.02 * n(rng));
    x = plant.Step(x, u);
    inputs->push_back(u);
    states->push_back(x);
  }
}

TEST(BuildResidualDataset, TargetsAreTheMismatchAgainstTheNominalModel) {
  std::vector<EgoState> states;
  std::vector<Input> inputs;
  DriveTrajectory(80, 1, &states, &inputs);
  KinematicBicycleModel nominal;
  GpDataset data;
  std::string error;
  ASSERT_TRUE(BuildResidualDataset(states, inputs, nominal, 50, &data, &error))
      << error;
  ASSERT_EQ(data.size(), 50);
  // Row r is transition t = 30 + r.
  for (int r : {0, 17, 49}) {
    const int t = 30 + r;
    double xu[6], fx[4];
    for (int i = 0; i < 4; ++i) xu[i] = states[t](i);
    xu[4] = inputs[t](0);
    xu[5] = inputs[t](1);
    nominal.Evaluate(xu, fx, nullptr);
    for (int i = 0; i < 6; ++i) EXPECT_EQ(data.inputs(r, i), xu[i]);
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(data.targets(r, i), states[t + 1](i) - fx[i], 1e-12);
    }
  }
  EXPECT_GT(data.targets.col(kV).cwiseAbs().maxCoeff(), 1e-4);
}

TEST(BuildResidualDataset, RejectsMismatchedSequences) {
  std::vector<EgoState> states(5, EgoState::Zero());
  std::vector<Input> inputs(5, Input::Zero());
  GpDataset data;
  std::string error;
  EXPECT_FALSE(BuildResidualDataset(states, inputs, KinematicBicycleModel(), 0,
                                    &data, &error));
  EXPECT_NE(error.find("5 inputs and 5 states"), std::string::npos) << error;
}

TEST(BuildObstacleDataset, WrapsHeadingIncrementsAcrossPi) {
  std::vector<ObstacleState> s = {ObstacleState(0, 0, M_PI - 0.05, 3),
                                  ObstacleState(0.3, 0, -M_PI + 0.05, 3),
                                  ObstacleState(0.6, 0, -M_PI + 0.15, 3.5)};
  GpDataset inc, next;
  ASSERT_TRUE(
      BuildObstacleDataset(s, ObstacleTarget::kIncrement, 0, &inc, nullptr));
  ASSERT_TRUE(
      BuildObstacleDataset(s, ObstacleTarget::kNextState, 0, &next, nullptr));
  ASSERT_EQ(inc.size(), 2);
  EXPECT_NEAR(inc.targets(0, kPhi), 0.1, 1e-12);
  EXPECT_NEAR(inc.targets(1, kV), 0.5, 1e-12);
  EXPECT_EQ(next.targets.row(1), s[2].transpose());
  EXPECT_EQ(inc.inputs.row(1), s[1].transpose());
}

// ---- GpResidualModel.

TEST(GpResidualModel, LearnsTheMismatchOfAShorterCarWithDrag) {
  std::vector<EgoState> states;
  std::vector<Input> inputs;
  DriveTrajectory(120, 2, &states, &inputs);
  KinematicBicycleModel nominal;
  GpDataset train;
  ASSERT_TRUE(
      BuildResidualDataset(states, inputs, nominal, 50, &train, nullptr));
  GpResidualModel g;
  GpFitReport report;
  ASSERT_TRUE(g.Fit(train, true, &report)) << report.message;
  // Held out: the step right after the window, same operating regime.
  std::vector<EgoState> s2;
  std::vector<Input> u2;
  DriveTrajectory(121, 2, &s2, &u2);
  double err_gp = 0.0, err_nominal = 0.0;
  for (int t = 100; t < 120; ++t) {
    double xu[6], fx[4], mean[4], var[4];
    for (int i = 0; i < 4; ++i) xu[i] = states[t](i);
    xu[4] = inputs[t](0);
    xu[5] = inputs[t](1);
    nominal.Evaluate(xu, fx, nullptr);
    ASSERT_TRUE(g.Predict(xu, mean, var, nullptr, nullptr));
    for (int i = 0; i < 4; ++i) {
      EXPECT_GT(var[i], 0.0);
      const double truth = states[t + 1](i) - fx[i];
      err_gp += std::pow(truth - mean[i], 2);
      err_nominal += truth * truth;
    }
  }
  EXPECT_LT(err_gp, 0.1 * err_nominal);
}

TEST(GpResidualModel, JacobiansMatchCentralDifferencesForEveryEgoFeatureMap) {
  std::vector<EgoState> states;
  std::vector<Input> inputs;
  DriveTrajectory(60, 3, &states, &inputs);
  GpDataset train;
  ASSERT_TRUE(BuildResidualDataset(states, inputs, KinematicBicycleModel(), 50,
                                   &train, nullptr));
  for (const char* features :
       {"identity", "ego_position_free", "ego_heading_trig"}) {
    SCOPED_TRACE(features);
    GpResidualModel::Options options;
    options.feature_map = features;
    GpResidualModel g(options);
    GpFitReport report;
    ASSERT_TRUE(g.Fit(train, false, &report)) << report.message;
    double xu[6];
    for (int i = 0; i < 4; ++i) xu[i] = states[40](i) + 0.05;
    xu[4] = inputs[40](0);
    xu[5] = inputs[40](1);
    double mean[4], var[4], dm[24], dv[24];
    ASSERT_TRUE(g.Predict(xu, mean, var, dm, dv));
    const auto fd_m = CentralDifference(
        [&](const double* in, double* out) {
          g.Predict(in, out, nullptr, nullptr, nullptr);
        },
        xu, 4, 6);
    const auto fd_v = CentralDifference(
        [&](const double* in, double* out) {
          g.Predict(in, nullptr, out, nullptr, nullptr);
        },
        xu, 4, 6);
    for (int i = 0; i < 24; ++i) {
      EXPECT_NEAR(dm[i], fd_m[i], 1e-6 * std::max(1.0, std::abs(fd_m[i])));
      EXPECT_NEAR(dv[i], fd_v[i], 1e-6 * std::max(1.0, std::abs(fd_v[i])));
    }
    // Position-free features: no sensitivity to x and y.
    if (std::string(features) != "identity") {
      for (int o = 0; o < 4; ++o) {
        EXPECT_EQ(dm[o * 6 + kX], 0.0);
        EXPECT_EQ(dv[o * 6 + kY], 0.0);
      }
    }
  }
}

TEST(GpResidualModel, PushKeepsTheWindowAtItsSize) {
  std::vector<EgoState> states;
  std::vector<Input> inputs;
  DriveTrajectory(70, 4, &states, &inputs);
  GpDataset all;
  ASSERT_TRUE(BuildResidualDataset(states, inputs, KinematicBicycleModel(), 0,
                                   &all, nullptr));
  GpDataset first{all.inputs.topRows(50), all.targets.topRows(50)};
  GpResidualModel g;
  ASSERT_TRUE(g.Fit(first, false, nullptr));
  for (int r = 50; r < all.size(); ++r) {
    const Vector xu = all.inputs.row(r).transpose();
    const Vector res = all.targets.row(r).transpose();
    GpFitReport report;
    ASSERT_TRUE(g.Push(xu.data(), res.data(), &report)) << report.message;
  }
  EXPECT_EQ(g.gp().NumPoints(), 50);
  EXPECT_TRUE(g.gp().Inputs().isApprox(all.inputs.bottomRows(50), 1e-12));
}

// A clone predicts as its original, to the bit, and is its own model after:
// sliding the clone leaves the original as it was.
TEST(GpResidualModel, CloneIsAnIndependentCopyOfTheFit) {
  std::vector<EgoState> states;
  std::vector<Input> inputs;
  DriveTrajectory(60, 4, &states, &inputs);
  GpDataset all;
  ASSERT_TRUE(BuildResidualDataset(states, inputs, KinematicBicycleModel(), 0,
                                   &all, nullptr));
  GpDataset first{all.inputs.topRows(40), all.targets.topRows(40)};
  GpResidualModel::Options options;
  options.feature_map = "ego_heading_trig";
  options.gp.window_size = 40;
  GpResidualModel g(options);
  EXPECT_FALSE(g.Clone()->fitted());
  ASSERT_TRUE(g.Fit(first, true, nullptr));
  auto copy = g.Clone();
  ASSERT_TRUE(copy->fitted());
  EXPECT_EQ(copy->options().feature_map, "ego_heading_trig");
  auto predict = [](const GpResidualModel& m, const Vector& xu) {
    Eigen::Matrix<double, 8, 1> out;
    double dmean[24];
    EXPECT_TRUE(
        m.Predict(xu.data(), out.data(), out.data() + 4, dmean, nullptr));
    return out;
  };
  const Vector probe = all.inputs.row(45).transpose();
  const Eigen::Matrix<double, 8, 1> before = predict(g, probe);
  EXPECT_EQ(predict(*copy, probe), before);
  for (int r = 40; r < all.size(); ++r) {
    const Vector xu = all.inputs.row(r).transpose();
    const Vector res = all.targets.row(r).transpose();
    ASSERT_TRUE(copy->Push(xu.data(), res.data(), nullptr));
  }
  EXPECT_NE(predict(*copy, probe), before);
  EXPECT_EQ(predict(g, probe), before);
}

TEST(GpResidualModel, BadOptionsGiveAnErrorOnFit) {
  GpResidualModel::Options options;
  options.feature_map = "obstacle_xyv";  // takes 4 inputs, not 6
  GpResidualModel g(options);
  EXPECT_FALSE(g.options_error().empty());
  GpDataset data{Matrix::Zero(5, 6), Matrix::Zero(5, 4)};
  GpFitReport report;
  EXPECT_FALSE(g.Fit(data, false, &report));
  EXPECT_NE(report.message.find("feature_map"), std::string::npos)
      << report.message;
  double xu[6] = {0}, m[4];
  EXPECT_FALSE(g.Predict(xu, m, nullptr, nullptr, nullptr));
}

// ---- GpTransitionModel.

std::vector<ObstacleState> TurningObstacle(int steps) {
  std::vector<ObstacleState> s;
  ObstacleState xi(0, 0, 0, 4.0);
  for (int t = 0; t <= steps; ++t) {
    s.push_back(xi);
    const double omega = 0.1 * std::sin(0.05 * t);
    xi(kX) += 0.1 * xi(kV) * std::cos(xi(kPhi));
    xi(kY) += 0.1 * xi(kV) * std::sin(xi(kPhi));
    xi(kPhi) += 0.1 * omega;
    xi(kV) += 0.1 * 0.3 * std::cos(0.1 * t);
  }
  return s;
}

TEST(GpTransitionModel, PredictsTheNextObstacleState) {
  const auto s = TurningObstacle(60);
  GpDataset data;
  ASSERT_TRUE(
      BuildObstacleDataset(s, ObstacleTarget::kIncrement, 50, &data, nullptr));
  for (const char* features : {"obstacle_xyv", "obstacle_heading_trig"}) {
    SCOPED_TRACE(features);
    GpTransitionModel::Options options;
    options.feature_map = features;
    GpTransitionModel env(options);
    GpFitReport report;
    ASSERT_TRUE(env.Fit(data, true, &report)) << report.message;
    for (int t = 40; t < 60; t += 5) {
      double next[4], var[4];
      ASSERT_TRUE(env.Predict(s[t].data(), next, var, nullptr, nullptr));
      EXPECT_NEAR(next[kX], s[t + 1](kX), 0.02);
      EXPECT_NEAR(next[kY], s[t + 1](kY), 0.02);
      EXPECT_NEAR(next[kV], s[t + 1](kV), 0.02);
    }
  }
}

TEST(GpTransitionModel, JacobianIsIdentityPlusTheIncrementJacobian) {
  const auto s = TurningObstacle(60);
  GpDataset data;
  ASSERT_TRUE(
      BuildObstacleDataset(s, ObstacleTarget::kIncrement, 50, &data, nullptr));
  GpTransitionModel::Options options;
  options.feature_map = "obstacle_heading_trig";
  GpTransitionModel env(options);
  ASSERT_TRUE(env.Fit(data, false, nullptr));
  double xi[4] = {s[30](0), s[30](1), s[30](2) + 0.01, s[30](3)};
  double m[4], v[4], dm[16], dv[16];
  ASSERT_TRUE(env.Predict(xi, m, v, dm, dv));
  const auto fd_m = CentralDifference(
      [&](const double* in, double* out) {
        env.Predict(in, out, nullptr, nullptr, nullptr);
      },
      xi, 4, 4);
  const auto fd_v = CentralDifference(
      [&](const double* in, double* out) {
        env.Predict(in, nullptr, out, nullptr, nullptr);
      },
      xi, 4, 4);
  for (int i = 0; i < 16; ++i) {
    EXPECT_NEAR(dm[i], fd_m[i], 1e-6);
    EXPECT_NEAR(dv[i], fd_v[i], 1e-6);
  }
  EXPECT_NEAR(dm[0 * 4 + 0], 1.0, 1e-6);  // position-free: dx+/dx = 1
}

TEST(GpTransitionModel, UnlearnedComponentsPersistWithZeroVariance) {
  const auto s = TurningObstacle(60);
  GpDataset data;
  ASSERT_TRUE(
      BuildObstacleDataset(s, ObstacleTarget::kIncrement, 50, &data, nullptr));
  GpTransitionModel::Options options;
  options.learned_outputs = {0, 1, 3};  // the paper's [x, y, v]
  GpTransitionModel env(options);
  ASSERT_TRUE(env.Fit(data, false, nullptr));
  double m[4], v[4], dm[16];
  ASSERT_TRUE(env.Predict(s[20].data(), m, v, dm, nullptr));
  EXPECT_EQ(m[kPhi], s[20](kPhi));
  EXPECT_EQ(v[kPhi], 0.0);
  EXPECT_GT(v[kX], 0.0);
  for (int c = 0; c < 4; ++c)
    EXPECT_EQ(dm[kPhi * 4 + c], c == kPhi ? 1.0 : 0.0);
}

TEST(GpTransitionModel, LearnsNextStatesDirectlyWhenAsked) {
  const auto s = TurningObstacle(60);
  GpDataset data;
  ASSERT_TRUE(
      BuildObstacleDataset(s, ObstacleTarget::kNextState, 50, &data, nullptr));
  GpTransitionModel::Options options;
  options.learn_increments = false;
  options.learned_outputs = {3};
  GpTransitionModel env(options);
  GpFitReport report;
  ASSERT_TRUE(env.Fit(data, true, &report)) << report.message;
  double m[4];
  ASSERT_TRUE(env.Predict(s[45].data(), m, nullptr, nullptr, nullptr));
  EXPECT_NEAR(m[kV], s[46](kV), 0.02);
}

TEST(GpTransitionModel, CloneIsAnIndependentCopyOfTheFit) {
  const auto s = TurningObstacle(60);
  GpDataset data;
  ASSERT_TRUE(
      BuildObstacleDataset(s, ObstacleTarget::kIncrement, 50, &data, nullptr));
  GpTransitionModel::Options options;
  options.learned_outputs = {0, 1, 3};
  GpTransitionModel env(options);
  ASSERT_TRUE(env.Fit(data, false, nullptr));
  auto copy = env.Clone();
  double a[8], b[8];
  ASSERT_TRUE(env.Predict(s[55].data(), a, a + 4, nullptr, nullptr));
  ASSERT_TRUE(copy->Predict(s[55].data(), b, b + 4, nullptr, nullptr));
  for (int i = 0; i < 8; ++i) EXPECT_EQ(b[i], a[i]) << i;
  EXPECT_EQ(copy->options().learned_outputs, options.learned_outputs);
  // Learning the copy's hyperparameters leaves the original's.
  ASSERT_TRUE(copy->Fit(data, true, nullptr));
  EXPECT_NE(copy->gp().hyperparameters()[0].ToLog(),
            env.gp().hyperparameters()[0].ToLog());
  ASSERT_TRUE(env.Predict(s[55].data(), b, b + 4, nullptr, nullptr));
  for (int i = 0; i < 8; ++i) EXPECT_EQ(b[i], a[i]) << i;
}

TEST(GpTransitionModel, RejectsBadLearnedOutputs) {
  GpTransitionModel::Options options;
  options.learned_outputs = {0, 0};
  GpTransitionModel env(options);
  EXPECT_NE(env.options_error().find("learned_outputs[1] = 0"),
            std::string::npos)
      << env.options_error();
}

}  // namespace
}  // namespace riskmpc

namespace riskmpc {
namespace {

TEST(MeanVarianceModel, LetsJetCodeCallTheResidualGp) {
  std::vector<EgoState> states;
  std::vector<Input> inputs;
  DriveTrajectory(60, 5, &states, &inputs);
  GpDataset train;
  ASSERT_TRUE(BuildResidualDataset(states, inputs, KinematicBicycleModel(), 50,
                                   &train, nullptr));
  GpResidualModel g;
  ASSERT_TRUE(g.Fit(train, false, nullptr));
  MeanVarianceModel mv(&g);
  ASSERT_EQ(mv.NumOutputs(), 8);
  ModelToFunctor<8, 6> functor(mv);
  using JetT = ceres::Jet<double, 6>;
  JetT xu[6], out[8];
  double xd[6];
  for (int i = 0; i < 6; ++i) {
    xd[i] = train.inputs(20, i) + 0.01;
    xu[i] = JetT(xd[i], i);
  }
  ASSERT_TRUE(functor(xu, out));
  double mean[4], var[4], dm[24], dv[24];
  ASSERT_TRUE(g.Predict(xd, mean, var, dm, dv));
  for (int o = 0; o < 4; ++o) {
    EXPECT_EQ(out[o].a, mean[o]);
    EXPECT_EQ(out[4 + o].a, var[o]);
    for (int c = 0; c < 6; ++c) {
      EXPECT_NEAR(out[o].v[c], dm[o * 6 + c], 1e-15);
      EXPECT_NEAR(out[4 + o].v[c], dv[o * 6 + c], 1e-15);
    }
  }
}

}  // namespace
}  // namespace riskmpc

namespace riskmpc {
namespace {

TEST(GpTransitionModel, PushSlidesTheWindowOfLearnedTargets) {
  const auto s = TurningObstacle(80);
  GpDataset all;
  ASSERT_TRUE(
      BuildObstacleDataset(s, ObstacleTarget::kIncrement, 0, &all, nullptr));
  GpTransitionModel::Options options;
  options.learned_outputs = {0, 1, 3};
  GpTransitionModel env(options);
  ASSERT_TRUE(
      env.Fit(GpDataset{all.inputs.topRows(50), all.targets.topRows(50)}, false,
              nullptr));
  for (int r = 50; r < all.size(); ++r) {
    const Vector xi = all.inputs.row(r).transpose();
    const Vector inc = all.targets.row(r).transpose();
    GpFitReport report;
    ASSERT_TRUE(env.Push(xi.data(), inc.data(), &report)) << report.message;
  }
  EXPECT_EQ(env.gp().NumPoints(), 50);
  const Matrix targets = env.gp().Targets();
  EXPECT_NEAR(targets(49, 0), all.targets(all.size() - 1, kX), 1e-12);
  EXPECT_NEAR(targets(49, 2), all.targets(all.size() - 1, kV), 1e-12);
}

TEST(GpResidualModel, ReportsBadDataInsteadOfCrashing) {
  GpResidualModel g;
  GpFitReport report;
  EXPECT_FALSE(
      g.Fit(GpDataset{Matrix::Zero(1, 6), Matrix::Zero(1, 4)}, true, &report));
  EXPECT_NE(report.message.find("M = 1"), std::string::npos) << report.message;
  Matrix x = Matrix::Random(10, 6), y = Matrix::Random(10, 4);
  y(3, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(g.Fit(GpDataset{x, y}, true, &report));
  EXPECT_NE(report.message.find("Y(3, 2)"), std::string::npos)
      << report.message;
  EXPECT_FALSE(g.Fit(GpDataset{x, y.leftCols(3)}, true, &report));
  EXPECT_NE(report.message.find("and 3"), std::string::npos) << report.message;
  EXPECT_FALSE(g.fitted());
}

TEST(GpResidualModel, LearningRaisesTheLikelihoodOverTheDefaults) {
  std::vector<EgoState> states;
  std::vector<Input> inputs;
  DriveTrajectory(60, 6, &states, &inputs);
  GpDataset train;
  ASSERT_TRUE(BuildResidualDataset(states, inputs, KinematicBicycleModel(), 50,
                                   &train, nullptr));
  GpResidualModel fixed, learned;
  GpFitReport fixed_report, learned_report;
  ASSERT_TRUE(fixed.Fit(train, false, &fixed_report));
  ASSERT_TRUE(learned.Fit(train, true, &learned_report))
      << learned_report.message;
  EXPECT_GT(learned_report.total_log_marginal_likelihood,
            fixed_report.total_log_marginal_likelihood)
      << learned_report.message;
  EXPECT_NEAR(learned_report.total_log_marginal_likelihood,
              learned.gp().LogMarginalLikelihood(), 1e-9);
}

}  // namespace
}  // namespace riskmpc
