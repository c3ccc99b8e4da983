// Type-II maximum likelihood for GP hyperparameters: maximises the log
// marginal likelihood over the log-parameters [log sf2, log l, log sn2] with
// its analytic gradient, by L-BFGS (ceres::GradientProblemSolver), from the
// given start and from seeded random restarts; the best end point wins.
//
//   riskmpc::GaussianProcess gp;
//   gp.Fit(X, Y, {riskmpc::GpHyperparameters::Default(6)}, nullptr);
//   riskmpc::HyperparameterFitOptions options;  // 5 restarts, seed 0
//   riskmpc::HyperparameterFitReport report;
//   riskmpc::LearnHyperparameters(options, &gp, &report);  // refits gp
//   double lml = report.log_marginal_likelihood;
#ifndef RISKMPC_LEARNING_HYPERPARAMETER_FIT_H_
#define RISKMPC_LEARNING_HYPERPARAMETER_FIT_H_

#include <cstdint>
#include <string>
#include <vector>

#include "riskmpc/core/types.h"
#include "riskmpc/learning/gaussian_process.h"

namespace riskmpc {

struct HyperparameterFitOptions {
  // Random starts after the given one, drawn uniformly in the box below
  // (scikit-learn's n_restarts_optimizer convention) from a generator seeded
  // with `seed`, so fits are reproducible.
  int num_restarts = 5;
  uint64_t seed = 0;
  int max_iterations = 200;  // L-BFGS iterations per start
  // Threads the starts (of every output, when each has its own
  // hyperparameters) run on, the caller's among them. Each start is its own
  // L-BFGS run and the best is taken in start order, so the result is the
  // same to the bit for any number of threads; only the time changes.
  int num_threads = 1;
  // Box on every log-parameter, by default scikit-learn's (1e-5, 1e5). The
  // search runs on the clamped parameters plus a quadratic penalty outside
  // the box, and the result is clamped.
  double min_log_parameter = -11.512925464970229;
  double max_log_parameter = 11.512925464970229;
  // Floor on every lengthscale (in the GP's input units, standardised by
  // default), above exp(min_log_parameter) when set. Default: none beyond
  // the box (scikit-learn's behaviour). A lengthscale far below the spread
  // of the data fits wiggles between the points; see docs/learning.md.
  double min_lengthscale = 0.0;
  bool IsValid(std::string* error) const;
};

struct HyperparameterFitReport {
  bool success = false;
  std::string message;
  double initial_log_marginal_likelihood = 0.0;  // at the given start
  double log_marginal_likelihood = 0.0;          // best, summed over outputs
  int num_starts = 0;
  int num_failed_starts = 0;  // starts where K could not be factored
};

// Z (M x d) and Y (M x p) in the units the kernel sees; one hyperparameter
// set shared by the p columns. initial fixes ARD (d lengthscales) or not (1).
// Fails on constant targets (the likelihood is unbounded as sn2 -> 0).
bool LearnHyperparameters(const Matrix& Z, const Matrix& Y,
                          const GpHyperparameters& initial,
                          const HyperparameterFitOptions& options,
                          GpHyperparameters* learned,
                          HyperparameterFitReport* report);

// Learns the hyperparameters of a fitted GP from its own (standardised)
// data, starting from its current ones (per output when not shared), and
// refits it. Constant outputs keep their hyperparameters (and are left out of
// a shared objective); report->message lists them. Fails when every output is
// constant. On failure gp is unchanged.
bool LearnHyperparameters(const HyperparameterFitOptions& options,
                          GaussianProcess* gp, HyperparameterFitReport* report);

}  // namespace riskmpc

#endif  // RISKMPC_LEARNING_HYPERPARAMETER_FIT_H_
