// Sample-set builders and exact oracles for discrete laws on the line,
// shared by the risk tests. The oracles are independent of the library's
// algorithms: CVaR by the sorted tail average with a fractional atom, W2 by
// the quantile (monotone) coupling.
#ifndef RISKMPC_TESTS_RISK_RISK_TEST_UTIL_H_
#define RISKMPC_TESTS_RISK_RISK_TEST_UTIL_H_

#include <Eigen/Core>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "riskmpc/propagation/loss_samples.h"
#include "riskmpc/risk/risk_measure.h"

namespace riskmpc {
namespace testing {

// Equal weights 1/N in both weight vectors, centre 0.
LossSamples EqualWeightSamples(const Eigen::VectorXd& values);
// Mean and covariance weights both equal to `weights`.
LossSamples WeightedSamples(const Eigen::VectorXd& values,
                            const Eigen::VectorXd& weights);
// N(0, 1) values times `scale` plus `offset`, equal weights.
LossSamples RandomEqualWeightSamples(int n, double scale, double offset,
                                     std::mt19937* rng);
// The 2n + 1 unscented points of a random Gaussian in R^n pushed through a
// random quadratic loss, with the standard scaled weights (alpha, beta = 2,
// kappa = 0). alpha = 1e-2 gives W_0 of about -1e4.
LossSamples RandomUnscentedSamples(int n, double alpha, std::mt19937* rng);

// CVaR_eps of sum_i w_i delta_{L_i} (w >= 0, sum 1): the mean of the worst
// (1 - eps) share, splitting the atom at the quantile.
double ExactCvar(const Eigen::VectorXd& values, const Eigen::VectorXd& weights,
                 double epsilon);
// W2 between two discrete laws on the line by the quantile coupling,
// integrating |F^-1(u) - G^-1(u)|^2 over u in [0, 1] exactly.
double Wasserstein2(const Eigen::VectorXd& values_p,
                    const Eigen::VectorXd& weights_p,
                    const Eigen::VectorXd& values_q,
                    const Eigen::VectorXd& weights_q);

// d f / d x at x by Richardson-extrapolated central differences.
double RichardsonDerivative(const std::function<double(double)>& f, double x,
                            double step);
// d rho / d L_i by RichardsonDerivative, for each sample value.
Eigen::VectorXd CentralDifferences(const RiskMeasure& rho,
                                   const LossSamples& samples, double step);

std::unique_ptr<RiskMeasure> CreateOrDie(const std::string& name,
                                         const RiskOptions& options = {});

}  // namespace testing
}  // namespace riskmpc

#endif  // RISKMPC_TESTS_RISK_RISK_TEST_UTIL_H_
