#include "riskmpc/learning/gaussian_process.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <thread>
#include <vector>

#include "riskmpc/learning/hyperparameter_fit.h"
#include "test_util.h"

namespace riskmpc {
namespace {

using testing::CentralDifference;
using testing::Close;
using testing::LoadReference;
using testing::SmoothData;
using testing::ToMatrix;
using testing::ToVector;

GpHyperparameters CaseHyper(const nlohmann::json& c) {
  GpHyperparameters h;
  h.signal_variance = c["signal_variance"];
  h.lengthscales = ToVector(c["lengthscales"]);
  h.noise_variance = c["noise_variance"];
  return h;
}

GaussianProcess::Options RawOptions() {
  GaussianProcess::Options o;
  o.standardize_inputs = false;
  o.standardize_outputs = false;
  return o;
}

TEST(GaussianProcess, MatchesScikitLearnMeanAndStdAtFixedHyperparameters) {
  const nlohmann::json ref = LoadReference();
  const Matrix x = ToMatrix(ref["X"]), y = ToMatrix(ref["Y"]);
  const Matrix xq = ToMatrix(ref["Xq"]);
  for (const auto& c : ref["cases"]) {
    SCOPED_TRACE(c["name"].get<std::string>());
    GaussianProcess::Options options = RawOptions();
    options.standardize_outputs = c["normalize_y"];  // sklearn normalize_y
    GaussianProcess gp(options);
    GpFitReport report;
    ASSERT_TRUE(gp.Fit(x, y, {CaseHyper(c)}, &report)) << report.message;
    EXPECT_EQ(report.jitter, 0.0);
    for (int q = 0; q < xq.rows(); ++q) {
      const Vector xi = xq.row(q).transpose();
      double mean[2], var[2];
      ASSERT_TRUE(gp.Predict(xi.data(), mean, var, nullptr, nullptr));
      for (int o = 0; o < 2; ++o) {
        const double m_ref = c["outputs"][o]["mean"][q];
        const double s_ref = c["outputs"][o]["std"][q];
        EXPECT_TRUE(Close(mean[o], m_ref, 1e-8)) << mean[o] << " vs " << m_ref;
        EXPECT_TRUE(Close(std::sqrt(var[o]), s_ref, 1e-8))
            << std::sqrt(var[o]) << " vs " << s_ref;
      }
    }
  }
}

TEST(GaussianProcess, ReportsTheLogMarginalLikelihoodOfScikitLearn) {
  const nlohmann::json ref = LoadReference();
  const Matrix x = ToMatrix(ref["X"]), y = ToMatrix(ref["Y"]);
  for (const auto& c : ref["cases"]) {
    SCOPED_TRACE(c["name"].get<std::string>());
    GaussianProcess::Options options = RawOptions();
    options.standardize_outputs = c["normalize_y"];
    GaussianProcess gp(options);
    GpFitReport report;
    ASSERT_TRUE(gp.Fit(x, y, {CaseHyper(c)}, &report)) << report.message;
    double total = 0.0;
    for (int o = 0; o < 2; ++o) {
      const double lml = c["outputs"][o]["lml"];
      EXPECT_TRUE(Close(report.log_marginal_likelihood[o], lml, 1e-6));
      total += lml;
    }
    EXPECT_TRUE(Close(gp.LogMarginalLikelihood(), total, 1e-6));
  }
}

TEST(GpLogMarginalLikelihood, MatchesScikitLearnValueAndLogParameterGradient) {
  const nlohmann::json ref = LoadReference();
  const Matrix x = ToMatrix(ref["X"]), y = ToMatrix(ref["Y"]);
  for (const auto& c : ref["cases"]) {
    if (c["normalize_y"]) continue;  // sklearn's gradient is on raw y here
    SCOPED_TRACE(c["name"].get<std::string>());
    for (int o = 0; o < 2; ++o) {
      double lml;
      Vector grad;
      std::string error;
      ASSERT_TRUE(GpLogMarginalLikelihood(x, y.col(o), CaseHyper(c), &lml,
                                          &grad, &error))
          << error;
      EXPECT_TRUE(Close(lml, c["outputs"][o]["lml"], 1e-6));
      const Vector g_ref = ToVector(c["outputs"][o]["lml_gradient"]);
      ASSERT_EQ(grad.size(), g_ref.size());
      EXPECT_TRUE(CaseHyper(c).ToLog().isApprox(
          ToVector(c["outputs"][o]["theta"]), 1e-12));
      for (int i = 0; i < grad.size(); ++i) {
        EXPECT_TRUE(Close(grad(i), g_ref(i), 1e-6))
            << i << ": " << grad(i) << " vs " << g_ref(i);
      }
    }
  }
}

TEST(GpLogMarginalLikelihood, SumsIndependentOutputs) {
  Matrix x, y;
  SmoothData(20, 3, 2, 7, &x, &y);
  const GpHyperparameters h = GpHyperparameters::Default(3);
  double both, first, second;
  Vector g_both, g_first, g_second;
  ASSERT_TRUE(GpLogMarginalLikelihood(x, y, h, &both, &g_both, nullptr));
  ASSERT_TRUE(
      GpLogMarginalLikelihood(x, y.col(0), h, &first, &g_first, nullptr));
  ASSERT_TRUE(
      GpLogMarginalLikelihood(x, y.col(1), h, &second, &g_second, nullptr));
  EXPECT_NEAR(both, first + second, 1e-9);
  EXPECT_TRUE(g_both.isApprox(g_first + g_second, 1e-10));
}

// Jacobians of mean and variance against central differences, with
// standardisation on and one hyperparameter set per output.
TEST(GaussianProcess, JacobiansMatchCentralDifferences) {
  Matrix x, y;
  SmoothData(30, 4, 3, 11, &x, &y);
  for (bool shared : {true, false}) {
    for (bool ard : {true, false}) {
      SCOPED_TRACE(std::string(shared ? "shared" : "per-output") +
                   (ard ? " ARD" : " isotropic"));
      GaussianProcess::Options options;
      options.share_hyperparameters = shared;
      GaussianProcess gp(options);
      std::vector<GpHyperparameters> hyper;
      for (int o = 0; o < (shared ? 1 : 3); ++o) {
        GpHyperparameters h = GpHyperparameters::Default(4, ard);
        for (int j = 0; j < h.lengthscales.size(); ++j) {
          h.lengthscales(j) = 0.7 + 0.2 * j + 0.1 * o;
        }
        h.signal_variance = 1.0 + 0.5 * o;
        hyper.push_back(h);
      }
      ASSERT_TRUE(gp.Fit(x, y, hyper, nullptr));
      const double xq[4] = {0.3, -1.1, 0.8, 1.7};
      double mean[3], var[3], dmean[12], dvar[12];
      ASSERT_TRUE(gp.Predict(xq, mean, var, dmean, dvar));
      const auto fd_mean = CentralDifference(
          [&](const double* in, double* out) {
            gp.Predict(in, out, nullptr, nullptr, nullptr);
          },
          xq, 3, 4);
      const auto fd_var = CentralDifference(
          [&](const double* in, double* out) {
            gp.Predict(in, nullptr, out, nullptr, nullptr);
          },
          xq, 3, 4);
      for (int i = 0; i < 12; ++i) {
        EXPECT_NEAR(dmean[i], fd_mean[i],
                    1e-6 * std::max(1.0, std::abs(fd_mean[i])));
        EXPECT_NEAR(dvar[i], fd_var[i],
                    1e-6 * std::max(1.0, std::abs(fd_var[i])));
      }
      // The Jacobian is not trivially zero.
      EXPECT_GT(Eigen::Map<Vector>(dvar, 12).norm(), 1e-3);
    }
  }
}

TEST(GaussianProcess, LatentVarianceIsTheNoisyOneMinusScaledNoise) {
  Matrix x, y;
  SmoothData(25, 3, 2, 3, &x, &y);
  GaussianProcess::Options latent_options;
  latent_options.variance = GpVariance::kLatent;
  GaussianProcess noisy, latent(latent_options);
  const GpHyperparameters h = GpHyperparameters::Default(3);
  ASSERT_TRUE(noisy.Fit(x, y, {h}, nullptr));
  ASSERT_TRUE(latent.Fit(x, y, {h}, nullptr));
  const double xq[3] = {0.1, 0.2, -0.3};
  double v_noisy[2], v_latent[2];
  ASSERT_TRUE(noisy.Predict(xq, nullptr, v_noisy, nullptr, nullptr));
  ASSERT_TRUE(latent.Predict(xq, nullptr, v_latent, nullptr, nullptr));
  for (int o = 0; o < 2; ++o) {
    const double mu = y.col(o).mean();
    const double s2 = (y.col(o).array() - mu).square().mean();
    EXPECT_NEAR(v_noisy[o] - v_latent[o], h.noise_variance * s2, 1e-12);
  }
}

// PredictBatch against Predict, input by input, to 1e-12 relative.
void ExpectBatchMatchesPointwise(const GaussianProcess& gp, const Matrix& xq) {
  Matrix mean, var;
  ASSERT_TRUE(gp.PredictBatch(xq, &mean, &var));
  const int p = gp.NumOutputs();
  std::vector<double> m(p), v(p);
  for (int q = 0; q < xq.rows(); ++q) {
    const Vector xi = xq.row(q).transpose();
    ASSERT_TRUE(gp.Predict(xi.data(), m.data(), v.data(), nullptr, nullptr));
    for (int o = 0; o < p; ++o) {
      EXPECT_NEAR(mean(q, o), m[o], 1e-12 * (1.0 + std::abs(m[o])))
          << "input " << q << ", output " << o;
      EXPECT_NEAR(var(q, o), v[o], 1e-12 * (1.0 + v[o]))
          << "input " << q << ", output " << o;
    }
  }
}

TEST(GaussianProcess, BatchPredictionEqualsPointwisePrediction) {
  Matrix x, y, xq, unused;
  SmoothData(40, 6, 4, 5, &x, &y);
  SmoothData(17, 6, 1, 6, &xq, &unused);
  GaussianProcess gp;
  ASSERT_TRUE(gp.Fit(x, y, {GpHyperparameters::Default(6)}, nullptr));
  Matrix mean, var, mean2, var2;
  ASSERT_TRUE(gp.PredictBatch(xq, &mean, &var));
  ASSERT_TRUE(gp.PredictBatch(xq.topRows(2), &mean2, &var2));  // small path
  EXPECT_TRUE(mean2.isApprox(mean.topRows(2), 1e-12));
  EXPECT_TRUE(var2.isApprox(var.topRows(2), 1e-12));
  for (int q = 0; q < xq.rows(); ++q) {
    const Vector xi = xq.row(q).transpose();
    double m[4], v[4];
    ASSERT_TRUE(gp.Predict(xi.data(), m, v, nullptr, nullptr));
    for (int o = 0; o < 4; ++o) {
      EXPECT_NEAR(mean(q, o), m[o], 1e-12);
      EXPECT_NEAR(var(q, o), v[o], 1e-12);
    }
  }
}

// 130 points (neither a multiple of the kernel's four rows nor of the
// substitution's eight) and 37 inputs: two full chunks and one of five.
TEST(GaussianProcess, BatchPredictionEqualsPointwisePredictionForUnevenSizes) {
  Matrix x, y, xq, unused;
  SmoothData(130, 6, 2, 9, &x, &y);
  SmoothData(37, 6, 1, 10, &xq, &unused);
  GaussianProcess gp;
  ASSERT_TRUE(gp.Fit(x, y, {GpHyperparameters::Default(6)}, nullptr));
  ExpectBatchMatchesPointwise(gp, xq);
}

TEST(GaussianProcess, BatchPredictionRejectsNonFiniteInputs) {
  Matrix x, y, xq, unused;
  SmoothData(30, 6, 1, 11, &x, &y);
  SmoothData(20, 6, 1, 12, &xq, &unused);
  GaussianProcess gp;
  ASSERT_TRUE(gp.Fit(x, y, {GpHyperparameters::Default(6)}, nullptr));
  Matrix mean, var;
  ASSERT_TRUE(gp.PredictBatch(xq, &mean, &var));
  for (double bad : {std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity(),
                     -std::numeric_limits<double>::infinity()}) {
    Matrix with_bad = xq;
    with_bad(17, 3) = bad;
    EXPECT_FALSE(gp.PredictBatch(with_bad, &mean, &var)) << bad;
    EXPECT_FALSE(gp.PredictBatch(with_bad.bottomRows(3), &mean, &var)) << bad;
    // Every position of a 5 x 6 batch: the check's vectors of sixteen
    // values and its scalar tail.
    for (int i = 0; i < 30; ++i) {
      Matrix small = xq.topRows(5);
      small.data()[i] = bad;
      EXPECT_FALSE(gp.PredictBatch(small, &mean, &var)) << bad << " at " << i;
    }
  }
}

// One factor per output, and a chunk of 16 inputs plus a padded one.
TEST(GaussianProcess, BatchPredictionEqualsPointwisePredictionPerOutput) {
  Matrix x, y, xq, unused;
  SmoothData(40, 6, 3, 7, &x, &y);
  SmoothData(21, 6, 1, 8, &xq, &unused);
  GaussianProcess::Options options;
  options.share_hyperparameters = false;
  options.variance = GpVariance::kLatent;
  GaussianProcess gp(options);
  std::vector<GpHyperparameters> hyper;
  for (int o = 0; o < 3; ++o) {
    hyper.push_back(GpHyperparameters::Default(6));
    hyper.back().lengthscales *= 0.5 + 0.4 * o;
    hyper.back().signal_variance = 0.7 + o;
  }
  ASSERT_TRUE(gp.Fit(x, y, hyper, nullptr));
  ExpectBatchMatchesPointwise(gp, xq);
}

TEST(GaussianProcess, InterpolatesTheDataWhenNoiseIsSmall) {
  Matrix x, y;
  SmoothData(15, 2, 1, 9, &x, &y);
  GaussianProcess::Options options;
  options.variance = GpVariance::kLatent;
  GaussianProcess gp(options);
  GpHyperparameters h = GpHyperparameters::Default(2);
  h.noise_variance = 1e-8;
  ASSERT_TRUE(gp.Fit(x, y, {h}, nullptr));
  for (int i = 0; i < x.rows(); ++i) {
    const Vector xi = x.row(i).transpose();
    double m, v;
    ASSERT_TRUE(gp.Predict(xi.data(), &m, &v, nullptr, nullptr));
    EXPECT_NEAR(m, y(i, 0), 1e-4);
    EXPECT_LT(v, 1e-5);
  }
}

// Far from the data (in lengthscales) the kernel is set to zero before it
// turns subnormal: the prediction is the prior, exactly, and no output is a
// subnormal number, whose arithmetic is two orders of magnitude slower.
TEST(GaussianProcess, PredictsThePriorFarFromTheDataWithoutSubnormals) {
  Matrix x(2, 2), y(2, 1);
  x << 0.0, 0.0, 1.0, 1.0;
  y << 0.5, -0.25;
  GpHyperparameters h = GpHyperparameters::Default(2);
  h.lengthscales = Vector::Constant(1, 0.01);
  h.signal_variance = 2.0;
  h.noise_variance = 1e-4;
  GaussianProcess gp(RawOptions());
  ASSERT_TRUE(gp.Fit(x, y, {h}, nullptr));
  auto normal_or_zero = [](double v) {
    return std::fpclassify(v) != FP_SUBNORMAL && std::isfinite(v);
  };
  // 38.5 lengthscales from (0, 0): kernel e^-741, subnormal if computed.
  const double far[2] = {0.385, 0.0};
  double m, v, mj[2], vj[2];
  ASSERT_TRUE(gp.Predict(far, &m, &v, mj, vj));
  EXPECT_EQ(m, 0.0);
  EXPECT_EQ(v, h.signal_variance + h.noise_variance);
  for (int j = 0; j < 2; ++j) {
    EXPECT_EQ(mj[j], 0.0);
    EXPECT_EQ(vj[j], 0.0);
  }
  // 33 lengthscales away the kernel, e^-544.5, is still used.
  const double near[2] = {0.33, 0.0};
  ASSERT_TRUE(gp.Predict(near, &m, &v, mj, vj));
  EXPECT_NE(m, 0.0);
  EXPECT_LT(std::abs(m), 1e-200);
  EXPECT_TRUE(normal_or_zero(m));
  for (int j = 0; j < 2; ++j) {
    EXPECT_TRUE(normal_or_zero(mj[j])) << mj[j];
    EXPECT_TRUE(normal_or_zero(vj[j])) << vj[j];
  }
}

TEST(GaussianProcess, CanBeCalledFromTwoThreadsAtOnce) {
  Matrix x, y;
  SmoothData(50, 6, 4, 21, &x, &y);
  GaussianProcess gp;
  ASSERT_TRUE(gp.Fit(x, y, {GpHyperparameters::Default(6)}, nullptr));
  auto run = [&gp](double offset, std::vector<double>* out) {
    for (int r = 0; r < 2000; ++r) {
      double xq[6], m[4], v[4], dm[24], dv[24];
      for (int j = 0; j < 6; ++j) xq[j] = offset + 1e-3 * (r % 50) + 0.1 * j;
      gp.Predict(xq, m, v, dm, dv);
      if (r % 50 == 49) out->insert(out->end(), dv, dv + 24);
    }
  };
  std::vector<double> a, b, a_serial;
  std::thread t1(run, 0.2, &a), t2(run, -0.5, &b);
  t1.join();
  t2.join();
  run(0.2, &a_serial);
  EXPECT_EQ(a, a_serial);
  EXPECT_EQ(a.size(), b.size());
}

// ---- Bad input: a status with a message naming the problem, no crash.

TEST(GaussianProcess, RejectsEmptyData) {
  GaussianProcess gp;
  GpFitReport report;
  EXPECT_FALSE(gp.Fit(Matrix(0, 3), Matrix(0, 1),
                      {GpHyperparameters::Default(3)}, &report));
  EXPECT_NE(report.message.find("empty"), std::string::npos) << report.message;
  double m;
  const double xq[3] = {0, 0, 0};
  EXPECT_FALSE(gp.Predict(xq, &m, nullptr, nullptr, nullptr));
}

TEST(GaussianProcess, RejectsASinglePoint) {
  GaussianProcess gp;
  GpFitReport report;
  EXPECT_FALSE(gp.Fit(Matrix::Ones(1, 3), Matrix::Ones(1, 1),
                      {GpHyperparameters::Default(3)}, &report));
  EXPECT_NE(report.message.find("M = 1"), std::string::npos) << report.message;
}

TEST(GaussianProcess, RejectsMismatchedDimensions) {
  Matrix x, y;
  SmoothData(10, 3, 1, 1, &x, &y);
  GaussianProcess gp;
  GpFitReport report;
  EXPECT_FALSE(
      gp.Fit(x, y.topRows(9), {GpHyperparameters::Default(3)}, &report));
  EXPECT_NE(report.message.find("9"), std::string::npos) << report.message;
  EXPECT_FALSE(gp.Fit(x, y, {GpHyperparameters::Default(4)}, &report));
  EXPECT_NE(report.message.find("lengthscales"), std::string::npos)
      << report.message;
}

TEST(GaussianProcess, RejectsNanAndInfNamingTheEntry) {
  Matrix x, y;
  SmoothData(10, 3, 2, 1, &x, &y);
  GaussianProcess gp;
  GpFitReport report;
  x(4, 2) = std::nan("");
  EXPECT_FALSE(gp.Fit(x, y, {GpHyperparameters::Default(3)}, &report));
  EXPECT_NE(report.message.find("X(4, 2)"), std::string::npos)
      << report.message;
  x(4, 2) = 0.0;
  y(7, 1) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(gp.Fit(x, y, {GpHyperparameters::Default(3)}, &report));
  EXPECT_NE(report.message.find("Y(7, 1)"), std::string::npos)
      << report.message;
  EXPECT_FALSE(gp.fitted());
}

TEST(GaussianProcess, RejectsBadHyperparametersNamingTheField) {
  Matrix x, y;
  SmoothData(10, 3, 1, 1, &x, &y);
  GaussianProcess gp;
  GpFitReport report;
  GpHyperparameters h = GpHyperparameters::Default(3);
  h.noise_variance = -1.0;
  EXPECT_FALSE(gp.Fit(x, y, {h}, &report));
  EXPECT_NE(report.message.find("noise_variance"), std::string::npos);
  EXPECT_NE(report.message.find("-1"), std::string::npos);
}

TEST(GaussianProcess, KeepsThePreviousFitWhenANewFitFails) {
  Matrix x, y;
  SmoothData(10, 3, 1, 1, &x, &y);
  GaussianProcess gp;
  ASSERT_TRUE(gp.Fit(x, y, {GpHyperparameters::Default(3)}, nullptr));
  double before, after;
  const double xq[3] = {0.1, 0.2, 0.3};
  gp.Predict(xq, &before, nullptr, nullptr, nullptr);
  Matrix bad = x;
  bad(0, 0) = std::nan("");
  EXPECT_FALSE(gp.Fit(bad, y, {GpHyperparameters::Default(3)}, nullptr));
  ASSERT_TRUE(gp.Predict(xq, &after, nullptr, nullptr, nullptr));
  EXPECT_EQ(before, after);
}

TEST(GaussianProcess, ReportsDuplicateInputsAndTheJitterTheyNeed) {
  Matrix x, y;
  SmoothData(12, 2, 1, 4, &x, &y);
  x.row(5) = x.row(2);
  x.row(9) = x.row(2);
  GaussianProcess::Options options;
  GaussianProcess gp(options);
  GpHyperparameters h = GpHyperparameters::Default(2);
  h.noise_variance = 1e-300;  // rounds away: K itself is singular
  GpFitReport report;
  ASSERT_TRUE(gp.Fit(x, y, {h}, &report)) << report.message;
  EXPECT_EQ(report.num_duplicate_inputs, 2);
  EXPECT_GT(report.jitter, 0.0);
  EXPECT_NE(report.message.find("duplicate"), std::string::npos);
  EXPECT_NE(report.message.find("jitter"), std::string::npos);
  double m, v;
  const double xq[2] = {0.0, 0.5};
  EXPECT_TRUE(gp.Predict(xq, &m, &v, nullptr, nullptr));
  EXPECT_TRUE(std::isfinite(m) && std::isfinite(v));
}

TEST(GaussianProcess, FailsWithAMessageWhenMaxJitterIsNotEnough) {
  Matrix x, y;
  SmoothData(12, 2, 1, 4, &x, &y);
  x.row(5) = x.row(2);
  GaussianProcess::Options options;
  options.initial_jitter = 1e-30;
  options.max_jitter = 1e-29;
  GaussianProcess gp(options);
  GpHyperparameters h = GpHyperparameters::Default(2);
  h.noise_variance = 1e-300;
  GpFitReport report;
  EXPECT_FALSE(gp.Fit(x, y, {h}, &report));
  EXPECT_NE(report.message.find("max_jitter"), std::string::npos)
      << report.message;
}

TEST(GaussianProcess, PredictsAConstantTargetAndWarns) {
  Matrix x, y;
  SmoothData(12, 2, 1, 4, &x, &y);
  y.setConstant(3.5);
  GaussianProcess gp;
  GpFitReport report;
  ASSERT_TRUE(gp.Fit(x, y, {GpHyperparameters::Default(2)}, &report));
  EXPECT_NE(report.message.find("constant"), std::string::npos);
  double m, v;
  const double xq[2] = {0.3, -0.4};
  ASSERT_TRUE(gp.Predict(xq, &m, &v, nullptr, nullptr));
  EXPECT_NEAR(m, 3.5, 1e-12);
  EXPECT_TRUE(std::isfinite(v));
}

TEST(GaussianProcess, PredictRejectsNonFiniteInput) {
  Matrix x, y;
  SmoothData(12, 2, 1, 4, &x, &y);
  GaussianProcess gp;
  ASSERT_TRUE(gp.Fit(x, y, {GpHyperparameters::Default(2)}, nullptr));
  const double xq[2] = {0.3, std::nan("")};
  double m;
  EXPECT_FALSE(gp.Predict(xq, &m, nullptr, nullptr, nullptr));
}

// ---- Sliding window.

TEST(GaussianProcess, SlideEqualsAFullRefitOfTheWindow) {
  Matrix x, y;
  SmoothData(80, 6, 4, 31, &x, &y);
  const int window = 50;
  for (bool shared : {true, false}) {
    SCOPED_TRACE(shared ? "shared" : "per-output");
    GaussianProcess::Options options;
    options.window_size = window;
    options.share_hyperparameters = shared;
    std::vector<GpHyperparameters> hyper(shared ? 1 : 4,
                                         GpHyperparameters::Default(6));
    if (!shared) hyper[2].lengthscales *= 0.8;
    GaussianProcess sliding(options);
    // Start below capacity: the first points only append.
    ASSERT_TRUE(sliding.Fit(x.topRows(30), y.topRows(30), hyper, nullptr));
    for (int i = 30; i < 80; ++i) {
      const Vector xi = x.row(i).transpose(), yi = y.row(i).transpose();
      GpFitReport report;
      ASSERT_TRUE(sliding.Slide(xi.data(), yi.data(), &report))
          << report.message;
    }
    EXPECT_EQ(sliding.NumPoints(), window);
    // Reference: same standardisation (that of the first fit) and the last
    // `window` points, factored from scratch.
    GaussianProcess::Options raw = options;
    raw.standardize_inputs = raw.standardize_outputs = false;
    GaussianProcess refit(raw);
    ASSERT_TRUE(refit.Fit(sliding.StandardizedInputs(),
                          sliding.StandardizedTargets(), hyper, nullptr));
    const Matrix z_expected = x.bottomRows(window);
    EXPECT_TRUE(sliding.Inputs().isApprox(z_expected, 1e-12));
    EXPECT_NEAR(sliding.LogMarginalLikelihood(), refit.LogMarginalLikelihood(),
                1e-10 * std::abs(refit.LogMarginalLikelihood()));
    const Matrix zs = sliding.StandardizedInputs();
    for (int q = 0; q < 5; ++q) {
      Vector xq = x.row(q).transpose() * 0.7;
      double m1[4], v1[4], dm1[24], dv1[24];
      ASSERT_TRUE(sliding.Predict(xq.data(), m1, v1, dm1, dv1));
      // Same query in the refit's (standardised) units.
      Matrix stats_x = x.topRows(30);
      Vector zq(6);
      for (int j = 0; j < 6; ++j) {
        const double mu = stats_x.col(j).mean();
        const double sd =
            std::sqrt((stats_x.col(j).array() - mu).square().mean());
        zq(j) = (xq(j) - mu) / sd;
      }
      double m2[4], v2[4];
      ASSERT_TRUE(refit.Predict(zq.data(), m2, v2, nullptr, nullptr));
      for (int o = 0; o < 4; ++o) {
        const double mu = y.col(o).head(30).mean();
        const double sd =
            std::sqrt((y.col(o).head(30).array() - mu).square().mean());
        EXPECT_NEAR(m1[o], mu + sd * m2[o],
                    1e-10 * std::max(1.0, std::abs(m1[o])));
        EXPECT_NEAR(v1[o], sd * sd * v2[o], 1e-10 * std::max(1.0, v1[o]));
      }
    }
  }
}

TEST(GaussianProcess, SlideRejectsNonFiniteData) {
  Matrix x, y;
  SmoothData(10, 2, 1, 4, &x, &y);
  GaussianProcess gp;
  ASSERT_TRUE(gp.Fit(x, y, {GpHyperparameters::Default(2)}, nullptr));
  const double xn[2] = {0.0, std::nan("")}, yn = 1.0;
  GpFitReport report;
  EXPECT_FALSE(gp.Slide(xn, &yn, &report));
  EXPECT_NE(report.message.find("x[1]"), std::string::npos);
  EXPECT_EQ(gp.NumPoints(), 10);
}

// ---- Hyperparameter learning.

TEST(LearnHyperparameters, ReachesScikitLearnsOptimum) {
  const nlohmann::json ref = LoadReference();
  const Matrix x = ToMatrix(ref["X"]), y = ToMatrix(ref["Y"]);
  for (int o = 0; o < 2; ++o) {
    SCOPED_TRACE(o);
    GaussianProcess gp(RawOptions());
    GpHyperparameters start = GpHyperparameters::Default(6);
    start.noise_variance = 0.1;  // sklearn's start
    ASSERT_TRUE(gp.Fit(x, y.col(o), {start}, nullptr));
    HyperparameterFitOptions options;
    HyperparameterFitReport report;
    ASSERT_TRUE(LearnHyperparameters(options, &gp, &report)) << report.message;
    const double sklearn_lml = ref["optimized"][o]["lml"];
    EXPECT_GE(report.log_marginal_likelihood, sklearn_lml - 1e-3);
    EXPECT_NEAR(gp.LogMarginalLikelihood(), report.log_marginal_likelihood,
                1e-8);
    EXPECT_GT(report.log_marginal_likelihood,
              report.initial_log_marginal_likelihood);
  }
}

TEST(LearnHyperparameters, IsReproducibleForAFixedSeed) {
  Matrix x, y;
  SmoothData(30, 3, 1, 8, &x, &y);
  HyperparameterFitOptions options;
  options.num_restarts = 2;
  GpHyperparameters a, b;
  ASSERT_TRUE(LearnHyperparameters(x, y, GpHyperparameters::Default(3), options,
                                   &a, nullptr));
  ASSERT_TRUE(LearnHyperparameters(x, y, GpHyperparameters::Default(3), options,
                                   &b, nullptr));
  EXPECT_EQ(a.ToLog(), b.ToLog());
}

// The starts run side by side, but each is its own L-BFGS run and the best is
// taken in start order: the one-thread fit is the oracle, to the bit.
TEST(LearnHyperparameters, GivesTheSameBitsOnAnyNumberOfThreads) {
  Matrix x, y;
  SmoothData(30, 3, 3, 8, &x, &y);
  HyperparameterFitOptions one;
  one.num_restarts = 3;
  GpHyperparameters sequential;
  HyperparameterFitReport sequential_report;
  ASSERT_TRUE(LearnHyperparameters(x, y, GpHyperparameters::Default(3), one,
                                   &sequential, &sequential_report));
  for (int threads : {2, 3, 8}) {
    SCOPED_TRACE(threads);
    HyperparameterFitOptions many = one;
    many.num_threads = threads;
    GpHyperparameters parallel;
    HyperparameterFitReport report;
    ASSERT_TRUE(LearnHyperparameters(x, y, GpHyperparameters::Default(3), many,
                                     &parallel, &report));
    EXPECT_EQ(parallel.ToLog(), sequential.ToLog());
    EXPECT_EQ(report.log_marginal_likelihood,
              sequential_report.log_marginal_likelihood);
    EXPECT_EQ(report.initial_log_marginal_likelihood,
              sequential_report.initial_log_marginal_likelihood);
    EXPECT_EQ(report.num_starts, 4);
  }

  // One GP per output: the starts of all three outputs share the threads.
  GaussianProcess::Options per_output;
  per_output.share_hyperparameters = false;
  const std::vector<GpHyperparameters> start(3, GpHyperparameters::Default(3));
  GaussianProcess gp1(per_output), gp4(per_output);
  ASSERT_TRUE(gp1.Fit(x, y, start, nullptr));
  ASSERT_TRUE(gp4.Fit(x, y, start, nullptr));
  HyperparameterFitOptions four = one;
  four.num_threads = 4;
  HyperparameterFitReport r1, r4;
  ASSERT_TRUE(LearnHyperparameters(one, &gp1, &r1)) << r1.message;
  ASSERT_TRUE(LearnHyperparameters(four, &gp4, &r4)) << r4.message;
  EXPECT_EQ(r4.num_starts, 12);
  EXPECT_EQ(r4.num_starts, r1.num_starts);
  EXPECT_EQ(r4.log_marginal_likelihood, r1.log_marginal_likelihood);
  for (int o = 0; o < 3; ++o) {
    EXPECT_EQ(gp4.hyperparameters()[o].ToLog(),
              gp1.hyperparameters()[o].ToLog())
        << "output " << o;
    // Each output's fit is the fit of that column alone.
    GpHyperparameters alone;
    ASSERT_TRUE(LearnHyperparameters(gp1.StandardizedInputs(),
                                     gp1.StandardizedTargets().col(o), start[o],
                                     one, &alone, nullptr));
    EXPECT_EQ(gp4.hyperparameters()[o].ToLog(), alone.ToLog())
        << "output " << o;
  }
  const double q[3] = {0.3, -0.2, 0.7};
  double m1[3], m4[3], v1[3], v4[3];
  ASSERT_TRUE(gp1.Predict(q, m1, v1, nullptr, nullptr));
  ASSERT_TRUE(gp4.Predict(q, m4, v4, nullptr, nullptr));
  for (int o = 0; o < 3; ++o) {
    EXPECT_EQ(m4[o], m1[o]);
    EXPECT_EQ(v4[o], v1[o]);
  }

  HyperparameterFitOptions none = one;
  none.num_threads = 0;
  std::string error;
  EXPECT_FALSE(none.IsValid(&error));
  EXPECT_NE(error.find("num_threads must be >= 1, got 0"), std::string::npos)
      << error;
}

TEST(LearnHyperparameters, FindsAStationaryPointOfTheLikelihood) {
  Matrix x, y;
  SmoothData(30, 2, 1, 12, &x, &y);
  GpHyperparameters learned;
  HyperparameterFitOptions options;
  options.num_restarts = 1;
  ASSERT_TRUE(LearnHyperparameters(x, y, GpHyperparameters::Default(2, false),
                                   options, &learned, nullptr));
  double lml;
  Vector grad;
  ASSERT_TRUE(GpLogMarginalLikelihood(x, y, learned, &lml, &grad, nullptr));
  EXPECT_LT(grad.norm(), 1e-4);
}

// Targets that vary faster than the inputs' spread: the likelihood prefers a
// lengthscale well below 1; with min_lengthscale = 1 the fit stops at the
// floor, where the likelihood still wants to go lower (KKT at the bound).
TEST(LearnHyperparameters, HoldsTheLengthscaleFloor) {
  const int m = 40;
  Matrix x(m, 1), y(m, 1);
  for (int i = 0; i < m; ++i) {
    x(i, 0) = -2.0 + 4.0 * i / (m - 1);
    y(i, 0) = std::sin(6.0 * x(i, 0));
  }
  HyperparameterFitOptions options;
  options.num_restarts = 2;
  GpHyperparameters free_fit, floored;
  ASSERT_TRUE(LearnHyperparameters(x, y, GpHyperparameters::Default(1), options,
                                   &free_fit, nullptr));
  ASSERT_LT(free_fit.lengthscales(0), 0.7);
  options.min_lengthscale = 1.0;
  ASSERT_TRUE(LearnHyperparameters(x, y, GpHyperparameters::Default(1), options,
                                   &floored, nullptr));
  EXPECT_GE(floored.lengthscales(0), 1.0);
  EXPECT_LT(floored.lengthscales(0), 1.001);
  double lml_free, lml_floored;
  Vector grad;
  ASSERT_TRUE(
      GpLogMarginalLikelihood(x, y, free_fit, &lml_free, nullptr, nullptr));
  ASSERT_TRUE(
      GpLogMarginalLikelihood(x, y, floored, &lml_floored, &grad, nullptr));
  EXPECT_LT(lml_floored, lml_free);
  EXPECT_LT(grad(1), 0.0);  // d LML / d log l: wants a shorter lengthscale
  options.min_lengthscale = -1.0;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("min_lengthscale"), std::string::npos);
}

TEST(LearnHyperparameters, RejectsConstantTargets) {
  Matrix x, y;
  SmoothData(12, 2, 1, 4, &x, &y);
  y.setConstant(2.0);
  GpHyperparameters learned;
  HyperparameterFitReport report;
  EXPECT_FALSE(LearnHyperparameters(x, y, GpHyperparameters::Default(2), {},
                                    &learned, &report));
  EXPECT_NE(report.message.find("constant"), std::string::npos);
}

TEST(LearnHyperparameters, SkipsConstantOutputsOfAFittedGp) {
  Matrix x, y;
  SmoothData(30, 2, 2, 14, &x, &y);
  y.col(0).setZero();  // e.g. a residual the nominal model gets right
  for (bool shared : {true, false}) {
    SCOPED_TRACE(shared ? "shared" : "per-output");
    GaussianProcess::Options options;
    options.share_hyperparameters = shared;
    GaussianProcess gp(options);
    std::vector<GpHyperparameters> start(shared ? 1 : 2,
                                         GpHyperparameters::Default(2));
    ASSERT_TRUE(gp.Fit(x, y, start, nullptr));
    HyperparameterFitOptions fit;
    fit.num_restarts = 1;
    HyperparameterFitReport report;
    ASSERT_TRUE(LearnHyperparameters(fit, &gp, &report)) << report.message;
    EXPECT_NE(report.message.find("constant output(s) 0"), std::string::npos)
        << report.message;
    // The varying output was learned: its likelihood is that of a direct fit.
    GpHyperparameters direct;
    ASSERT_TRUE(LearnHyperparameters(
        gp.StandardizedInputs(), gp.StandardizedTargets().col(1),
        GpHyperparameters::Default(2), fit, &direct, nullptr));
    double lml_direct, lml_model;
    ASSERT_TRUE(GpLogMarginalLikelihood(gp.StandardizedInputs(),
                                        gp.StandardizedTargets().col(1), direct,
                                        &lml_direct, nullptr, nullptr));
    ASSERT_TRUE(GpLogMarginalLikelihood(
        gp.StandardizedInputs(), gp.StandardizedTargets().col(1),
        gp.hyperparameters()[1], &lml_model, nullptr, nullptr));
    EXPECT_NEAR(lml_model, lml_direct, 1e-6);
  }
}

TEST(LearnHyperparameters, LearnsOneSetPerOutputWhenNotShared) {
  Matrix x, y;
  SmoothData(30, 2, 2, 13, &x, &y);
  y.col(1) = 0.01 * y.col(1) + x.col(0);  // a different, smoother output
  GaussianProcess::Options options;
  options.share_hyperparameters = false;
  GaussianProcess gp(options);
  ASSERT_TRUE(gp.Fit(
      x, y, {GpHyperparameters::Default(2), GpHyperparameters::Default(2)},
      nullptr));
  HyperparameterFitOptions fit;
  fit.num_restarts = 1;
  HyperparameterFitReport report;
  ASSERT_TRUE(LearnHyperparameters(fit, &gp, &report)) << report.message;
  EXPECT_NE(gp.hyperparameters()[0].ToLog(), gp.hyperparameters()[1].ToLog());
  // Each set maximises its own output's likelihood: no worse than sharing.
  GaussianProcess shared;
  ASSERT_TRUE(shared.Fit(x, y, {GpHyperparameters::Default(2)}, nullptr));
  HyperparameterFitReport shared_report;
  ASSERT_TRUE(LearnHyperparameters(fit, &shared, &shared_report));
  EXPECT_GE(report.log_marginal_likelihood,
            shared_report.log_marginal_likelihood - 1e-6);
}

}  // namespace
}  // namespace riskmpc
