#include "riskmpc/learning/hyperparameter_fit.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <random>
#include <thread>
#include <vector>

#include "rbf_internal.h"

namespace riskmpc {

using internal::Num;

namespace {

// -LML at the clamped log-parameters, plus a quadratic wall outside the box
// so that L-BFGS, which is unconstrained, is pushed back inside.
class NegativeLogMarginalLikelihood final : public ceres::FirstOrderFunction {
 public:
  NegativeLogMarginalLikelihood(const Matrix& z, const Matrix& y,
                                const Vector& lo, const Vector& hi)
      : z_(z), y_(y), n_(static_cast<int>(lo.size())), lo_(lo), hi_(hi) {}

  bool Evaluate(const double* parameters, double* cost,
                double* gradient) const override {
    Vector theta(n_), excess(n_);
    for (int i = 0; i < n_; ++i) {
      theta(i) = std::min(hi_(i), std::max(lo_(i), parameters[i]));
      excess(i) = parameters[i] - theta(i);
    }
    double lml;
    Vector grad;
    if (!GpLogMarginalLikelihood(z_, y_, GpHyperparameters::FromLog(theta),
                                 &lml, gradient ? &grad : nullptr, nullptr)) {
      return false;
    }
    constexpr double kWall = 1e3;
    *cost = -lml + 0.5 * kWall * excess.squaredNorm();
    if (gradient != nullptr) {
      for (int i = 0; i < n_; ++i) {
        gradient[i] = (excess(i) == 0.0 ? -grad(i) : 0.0) + kWall * excess(i);
      }
    }
    return std::isfinite(*cost);
  }
  int NumParameters() const override { return n_; }

 private:
  const Matrix& z_;
  const Matrix& y_;
  int n_;
  const Vector lo_, hi_;
};

// Runs task(i) for i in [0, n) on up to num_threads threads (the caller's
// among them). Tasks write only their own results, so the outcome does not
// depend on the number of threads or on their timing.
template <typename Task>
void ForEachTask(int n, int num_threads, const Task& task) {
  const int threads = std::max(1, std::min(num_threads, n));
  if (threads == 1) {
    for (int i = 0; i < n; ++i) task(i);
    return;
  }
  std::atomic<int> next(0);
  auto work = [&]() {
    for (int i = next++; i < n; i = next++) task(i);
  };
  std::vector<std::thread> pool;
  pool.reserve(threads - 1);
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
}

// One fit's data and its starts, drawn in order from the seeded generator
// before any start runs.
struct FitProblem {
  const Matrix* z = nullptr;
  Matrix y;
  Vector lo, hi;
  std::vector<Vector> starts;  // the given start first
};

// What one start reached: its likelihood at the start and at the end point.
struct StartResult {
  bool started = false;  // the start could be evaluated
  bool ended = false;    // and so could its end point
  double lml0 = 0.0;
  double lml = 0.0;
  Vector theta;
};

// Checks the inputs of a fit and builds its box and starts; false with the
// message in report otherwise.
bool PrepareFit(const Matrix& Z, const Matrix& Y,
                const GpHyperparameters& initial,
                const HyperparameterFitOptions& options, FitProblem* fit,
                HyperparameterFitReport* report) {
  std::string error;
  if (!options.IsValid(&error) ||
      !initial.IsValid(static_cast<int>(Z.cols()), &error)) {
    report->message = error;
    return false;
  }
  if (Z.rows() < 2 || Y.rows() != Z.rows() || Y.cols() == 0) {
    report->message = "need M >= 2 points with matching Z (" +
                      std::to_string(Z.rows()) + " rows) and Y (" +
                      std::to_string(Y.rows()) + " x " +
                      std::to_string(Y.cols()) + ")";
    return false;
  }
  if (!internal::AllFinite(Z, "Z", &error) ||
      !internal::AllFinite(Y, "Y", &error)) {
    report->message = error;
    return false;
  }
  for (int o = 0; o < Y.cols(); ++o) {
    const double range = Y.col(o).maxCoeff() - Y.col(o).minCoeff();
    if (!(range > 1e-12 * std::max(1.0, Y.col(o).cwiseAbs().maxCoeff()))) {
      report->message = "target column " + std::to_string(o) +
                        " is constant (" + Num(Y(0, o)) +
                        "): its likelihood has no maximum";
      return false;
    }
  }
  const Vector theta0 = initial.ToLog();
  const int np = static_cast<int>(theta0.size());
  // The box in theta order [log sf2, log l_1..l_L, log sn2]; lengthscales
  // may have a higher floor than the other parameters.
  fit->lo = Vector::Constant(np, options.min_log_parameter);
  fit->hi = Vector::Constant(np, options.max_log_parameter);
  fit->lo.segment(1, np - 2).setConstant(
      std::max(options.min_log_parameter, std::log(options.min_lengthscale)));
  fit->z = &Z;
  fit->y = Y;
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  fit->starts.clear();
  for (int start = 0; start <= options.num_restarts; ++start) {
    Vector theta = theta0;
    if (start > 0) {
      for (int i = 0; i < np; ++i) {
        theta(i) = fit->lo(i) + (fit->hi(i) - fit->lo(i)) * uniform(rng);
      }
    }
    fit->starts.push_back(theta.cwiseMax(fit->lo).cwiseMin(fit->hi));
  }
  return true;
}

// L-BFGS from one start. Each call has its own problem, so calls may run
// side by side.
StartResult RunStart(const FitProblem& fit, const Vector& start,
                     const HyperparameterFitOptions& options) {
  StartResult result;
  Vector theta = start;
  if (!GpLogMarginalLikelihood(*fit.z, fit.y, GpHyperparameters::FromLog(theta),
                               &result.lml0, nullptr, nullptr)) {
    return result;
  }
  result.started = true;
  ceres::GradientProblem problem(
      new NegativeLogMarginalLikelihood(*fit.z, fit.y, fit.lo, fit.hi));
  ceres::GradientProblemSolver::Options solver_options;
  solver_options.line_search_direction_type = ceres::LBFGS;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.logging_type = ceres::SILENT;
  solver_options.function_tolerance = 1e-12;
  solver_options.gradient_tolerance = 1e-9;
  solver_options.parameter_tolerance = 1e-12;
  ceres::GradientProblemSolver::Summary summary;
  ceres::Solve(solver_options, problem, theta.data(), &summary);
  theta = theta.cwiseMax(fit.lo).cwiseMin(fit.hi);
  if (!GpLogMarginalLikelihood(*fit.z, fit.y, GpHyperparameters::FromLog(theta),
                               &result.lml, nullptr, nullptr)) {
    return result;
  }
  result.ended = true;
  result.theta = theta;
  return result;
}

// Every start of every fit, side by side on options.num_threads threads;
// results[f][i] is start i of fits[f].
std::vector<std::vector<StartResult>> RunStarts(
    const std::vector<FitProblem>& fits,
    const HyperparameterFitOptions& options) {
  std::vector<std::vector<StartResult>> results(fits.size());
  std::vector<std::pair<int, int>> tasks;  // (fit, start)
  for (size_t f = 0; f < fits.size(); ++f) {
    results[f].resize(fits[f].starts.size());
    for (size_t i = 0; i < fits[f].starts.size(); ++i) {
      tasks.emplace_back(static_cast<int>(f), static_cast<int>(i));
    }
  }
  ForEachTask(static_cast<int>(tasks.size()), options.num_threads, [&](int t) {
    const auto [f, i] = tasks[t];
    results[f][i] = RunStart(fits[f], fits[f].starts[i], options);
  });
  return results;
}

// The best end point of a fit's starts, taken in start order (the first of
// equal likelihoods wins), with the counts of the report.
bool FinishFit(const std::vector<StartResult>& results,
               GpHyperparameters* learned, HyperparameterFitReport* report) {
  double best = -std::numeric_limits<double>::infinity();
  Vector best_theta;
  for (size_t start = 0; start < results.size(); ++start) {
    const StartResult& r = results[start];
    ++report->num_starts;
    if (!r.started) {
      ++report->num_failed_starts;
      continue;
    }
    if (start == 0) report->initial_log_marginal_likelihood = r.lml0;
    if (!r.ended) {
      ++report->num_failed_starts;
      continue;
    }
    if (r.lml > best) {
      best = r.lml;
      best_theta = r.theta;
    }
  }
  if (best_theta.size() == 0) {
    report->message =
        "no start could be evaluated: K + sn2 I was never "
        "positive definite";
    return false;
  }
  *learned = GpHyperparameters::FromLog(best_theta);
  report->log_marginal_likelihood = best;
  report->success = true;
  return true;
}

}  // namespace

bool HyperparameterFitOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = "HyperparameterFitOptions." + m;
    return false;
  };
  if (num_restarts < 0) {
    return fail("num_restarts must be >= 0, got " +
                std::to_string(num_restarts));
  }
  if (max_iterations < 1) {
    return fail("max_iterations must be >= 1, got " +
                std::to_string(max_iterations));
  }
  if (num_threads < 1) {
    return fail("num_threads must be >= 1, got " + std::to_string(num_threads));
  }
  if (!(min_lengthscale >= 0.0) || !std::isfinite(min_lengthscale)) {
    return fail("min_lengthscale must be finite and >= 0, got " +
                Num(min_lengthscale));
  }
  if (!std::isfinite(min_log_parameter) || !std::isfinite(max_log_parameter) ||
      !(min_log_parameter < max_log_parameter)) {
    return fail("min_log_parameter < max_log_parameter required, got " +
                Num(min_log_parameter) + " and " + Num(max_log_parameter));
  }
  return true;
}

bool LearnHyperparameters(const Matrix& Z, const Matrix& Y,
                          const GpHyperparameters& initial,
                          const HyperparameterFitOptions& options,
                          GpHyperparameters* learned,
                          HyperparameterFitReport* report) {
  HyperparameterFitReport local;
  if (report == nullptr) report = &local;
  *report = HyperparameterFitReport();
  std::vector<FitProblem> fits(1);
  if (!PrepareFit(Z, Y, initial, options, &fits[0], report)) return false;
  return FinishFit(RunStarts(fits, options)[0], learned, report);
}

bool LearnHyperparameters(const HyperparameterFitOptions& options,
                          GaussianProcess* gp,
                          HyperparameterFitReport* report) {
  HyperparameterFitReport local;
  if (report == nullptr) report = &local;
  *report = HyperparameterFitReport();
  if (gp == nullptr || !gp->fitted()) {
    report->message = "LearnHyperparameters needs a fitted GaussianProcess";
    return false;
  }
  const Matrix z = gp->StandardizedInputs();
  const Matrix y = gp->StandardizedTargets();
  // Constant outputs (e.g. a residual component the nominal model gets
  // exactly right) have no likelihood maximum: they keep their
  // hyperparameters and are left out of a shared objective.
  std::vector<int> varying;
  std::string skipped;
  for (int o = 0; o < y.cols(); ++o) {
    const double range = y.col(o).maxCoeff() - y.col(o).minCoeff();
    if (range > 1e-12 * std::max(1.0, y.col(o).cwiseAbs().maxCoeff())) {
      varying.push_back(o);
    } else {
      skipped += (skipped.empty() ? "" : ", ") + std::to_string(o);
    }
  }
  if (varying.empty()) {
    report->message = "every target column is constant: nothing to learn";
    return false;
  }
  std::vector<GpHyperparameters> learned = gp->hyperparameters();
  if (gp->options().share_hyperparameters) {
    Matrix yv(y.rows(), varying.size());
    for (size_t a = 0; a < varying.size(); ++a) yv.col(a) = y.col(varying[a]);
    GpHyperparameters h;
    if (!LearnHyperparameters(z, yv, gp->hyperparameters()[0], options, &h,
                              report)) {
      return false;
    }
    learned.assign(1, h);
  } else {
    // One fit per output; all their starts run side by side, and each
    // output's result is taken as if alone.
    // The fits of the outputs up to the first that cannot be set up (whose
    // report is then given after those before it, in output order).
    const int nv = static_cast<int>(varying.size());
    std::vector<FitProblem> fits;
    std::vector<HyperparameterFitReport> reports(nv);
    for (int a = 0; a < nv; ++a) {
      fits.emplace_back();
      if (!PrepareFit(z, y.col(varying[a]), gp->hyperparameters()[varying[a]],
                      options, &fits.back(), &reports[a])) {
        fits.pop_back();
        break;
      }
    }
    const std::vector<std::vector<StartResult>> results =
        RunStarts(fits, options);
    HyperparameterFitReport total;
    for (int a = 0; a < nv; ++a) {
      const int o = varying[a];
      GpHyperparameters h;
      HyperparameterFitReport& r = reports[a];
      if (a == static_cast<int>(fits.size()) ||
          !FinishFit(results[a], &h, &r)) {
        *report = r;
        report->message = "output " + std::to_string(o) + ": " + r.message;
        return false;
      }
      learned[o] = h;
      total.initial_log_marginal_likelihood +=
          r.initial_log_marginal_likelihood;
      total.log_marginal_likelihood += r.log_marginal_likelihood;
      total.num_starts += r.num_starts;
      total.num_failed_starts += r.num_failed_starts;
    }
    *report = total;
  }
  if (!skipped.empty()) {
    report->message = "constant output(s) " + skipped +
                      " kept their hyperparameters and are not in "
                      "log_marginal_likelihood";
  }
  GpFitReport fit;
  if (!gp->Refit(learned, &fit)) {
    report->success = false;
    report->message =
        "refit with the learned hyperparameters failed: " + fit.message;
    return false;
  }
  report->success = true;
  return true;
}

}  // namespace riskmpc
