#include "riskmpc/solvers/mpc_controller.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <future>
#include <system_error>
#include <utility>

#include "nlp_evaluator.h"
#include "riskmpc/core/geometry.h"
#include "riskmpc/learning/gp_dataset.h"

namespace riskmpc {
namespace {

// An obstacle that moves farther than this in one step has jumped (a
// tracking fault or a new object): its learning window starts again.
constexpr double kObstacleJump = 10.0;  // [m]

// Whether a fit of `models` (Options::refit_models' values) learns the ego
// residual, the obstacles.
bool FitsEgo(const std::string& models) { return models != "obstacles"; }
bool FitsObstacles(const std::string& models) { return models != "ego"; }
// Below this speed the car counts as at rest for plan acceptance.
constexpr double kRestSpeed = 0.1;  // [m/s]

// Writes the wall time of its scope to *seconds when the scope ends.
class StageTimer {
 public:
  explicit StageTimer(double* seconds) : seconds_(seconds) {}
  ~StageTimer() { *seconds_ = timer_.Seconds(); }
  StageTimer(const StageTimer&) = delete;
  StageTimer& operator=(const StageTimer&) = delete;

 private:
  double* seconds_;
  internal::WallTimer timer_;
};

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3g", v);
  return buf;
}

// Moves per-control values (a plan in the problem's variables, IPOPT's
// bound multipliers), two per stage, one stage earlier; the last stage
// keeps its own.
void ShiftControls(Eigen::VectorXd* v) {
  const Eigen::Index n = v->size();
  if (n > 2) v->head(n - 2) = v->tail(n - 2).eval();
}

bool AllFinite(const Observation& obs) {
  if (!obs.ego.allFinite() || !obs.last_input.allFinite()) return false;
  for (const ObstacleState& o : obs.obstacles) {
    if (!o.allFinite()) return false;
  }
  return true;
}

}  // namespace

// Declared last in the struct, the future is destroyed first, and its
// destructor waits for the thread that uses the models.
struct MpcController::PendingFit {
  std::unique_ptr<GpResidualModel> ego;
  std::vector<std::unique_ptr<GpTransitionModel>> obstacles;
  std::string message;  // why the fit failed, as FitModels writes it
  std::string models;   // what it learns (FitModels' `models`)
  int stages_left = 0;
  bool stale = false;  // a window was reset after the fit started
  std::future<bool> fitted;
};

NlpSolverOptions MpcController::Options::DefaultSolverOptions() {
  NlpSolverOptions o;
  // Real-time iteration budget: warm-started from the shifted plan, a few
  // Gauss-Newton iterations per stage get within a fraction of a percent of
  // the optimum, and the next stage continues from there; a feasible plan
  // at the cap is applied. The presets give sqp 6 (methods.cc).
  o.max_iterations = 20;
  o.max_time_seconds = 2.0;  // a safety net: the iteration cap binds
  // sqp: a relative decrease of 1e-6 of a tracking cost is far below what
  // the next stage's re-solve changes; the Gauss-Newton tail is not worth
  // its iterations in the loop.
  o.sqp_decrease_tolerance = 1e-6;
  return o;
}

bool MpcController::Options::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = "MpcController::Options." + m;
    return false;
  };
  if (window < 2)
    return fail("window (M) must be >= 2, got " + std::to_string(window));
  std::string why;
  if (!IsValidFitSchedule(fit_delay, refit_every, refit_models, &why)) {
    return fail(why);
  }
  if (!(accept_violation >= 0.0)) return fail("accept_violation must be >= 0");
  if (fallback_plan_stages < 0)
    return fail("fallback_plan_stages must be >= 0");
  if (!propagator.IsValid(error) || !risk_options.IsValid(error) ||
      !solver_options.IsValid(error) || !problem.IsValid(error) ||
      !nominal.IsValid(error) || !ego_gp.IsValid(error) ||
      !obstacle_gp.IsValid(error)) {
    return false;
  }
  return true;
}

bool MpcController::Options::IsValidFitSchedule(int fit_delay, int refit_every,
                                                const std::string& refit_models,
                                                std::string* error) {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (refit_every < 0) {
    return fail("refit_every must be >= 0, got " + std::to_string(refit_every));
  }
  if (fit_delay < 0) {
    return fail("fit_delay must be >= 0, got " + std::to_string(fit_delay));
  }
  if (refit_every > 0 && fit_delay >= refit_every) {
    return fail("fit_delay (" + std::to_string(fit_delay) +
                ") must be below refit_every (" + std::to_string(refit_every) +
                "): a fit must be taken up before the next one starts");
  }
  if (refit_models != "all" && refit_models != "ego" &&
      refit_models != "obstacles") {
    return fail("refit_models must be all, ego or obstacles, got \"" +
                refit_models + "\"");
  }
  return true;
}

MpcController::MpcController(Options options)
    : options_(std::move(options)), nominal_(options_.nominal) {}

MpcController::~MpcController() = default;

bool MpcController::Reset(const Scenario& scenario, std::string* error) {
  // A failed Reset leaves no problem behind (they reference the plugins), so
  // Compute falls back instead of using half-replaced parts.
  problem_.reset();
  nominal_problem_.reset();
  pending_fit_.reset();  // waits for a fit of the run before
  if (!options_.IsValid(error)) return false;
  scenario_ = scenario;
  if (std::abs(scenario.ts - options_.nominal.ts) > 1e-12) {
    if (error) {
      *error = "scenario ts " + std::to_string(scenario.ts) +
               " differs from the nominal model's " +
               std::to_string(options_.nominal.ts);
    }
    return false;
  }
  reference_ = std::make_unique<ReferencePath>(scenario);
  if (reference_->path().empty()) {
    if (error) *error = "the scenario's reference path is empty";
    return false;
  }
  loss_ = std::make_unique<SafetyLoss>(scenario.SafetyRadius());
  propagator_ =
      CreatePropagator(options_.propagation, options_.propagator, error);
  if (!propagator_) return false;
  // The nominal MPC (Vanilla-MPC, and Algorithm 1 before the window fills)
  // propagates the nominal model alone: every propagator is exact there;
  // the UT is used for it.
  nominal_propagator_ = CreatePropagator("ut", options_.propagator, error);
  if (!nominal_propagator_) return false;
  risk_ = CreateRiskMeasure(options_.risk, options_.risk_options, error);
  if (!risk_) return false;
  nominal_risk_ = CreateRiskMeasure("mean", options_.risk_options, error);
  if (!nominal_risk_) return false;
  solver_ = CreateNlpSolver(options_.solver, options_.solver_options, error);
  if (!solver_) return false;
  MpcProblemOptions po = options_.problem;
  po.lane_constraints = po.lane_constraints && scenario.road.left_limit < 1e8 &&
                        scenario.road.right_limit > -1e8;
  problem_ = std::make_unique<MpcProblem>(*propagator_, *risk_, po);
  nominal_problem_ =
      std::make_unique<MpcProblem>(*nominal_propagator_, *nominal_risk_, po);

  GpResidualModel::Options ego = options_.ego_gp;
  ego.gp.window_size = options_.window;
  ego_gp_ = std::make_unique<GpResidualModel>(ego);
  obstacle_gps_.clear();
  ego_inputs_.clear();
  ego_targets_.clear();
  obs_inputs_.clear();
  obs_targets_.clear();
  learning_active_ = false;
  stages_since_fit_ = 0;
  z_.setZero(2 * po.horizon);
  have_plan_ = false;
  plan_age_ = 0;
  warm_ = SolverWarmStart();
  last_means_.clear();
  return true;
}

void MpcController::Learn(const std::vector<Observation>& history,
                          StageReport* report) {
  const size_t t = history.size() - 1;
  if (t < 1) return;
  const Observation& prev = history[t - 1];
  const Observation& cur = history[t];
  if (!AllFinite(prev) || !AllFinite(cur)) return;
  const int M = options_.window;

  // Ego residual g = x(t) - f(x(t-1), u(t-1)).
  Eigen::Matrix<double, 6, 1> xu;
  xu << prev.ego, cur.last_input;
  EgoState pred;
  nominal_.Evaluate(xu.data(), pred.data(), nullptr);
  EgoState g = cur.ego - pred;
  g[kPhi] = WrapAngle(g[kPhi]);
  ego_inputs_.push_back(xu);
  ego_targets_.push_back(g);
  if (static_cast<int>(ego_inputs_.size()) > M) {
    ego_inputs_.pop_front();
    ego_targets_.pop_front();
  }

  // Obstacle transitions; a change in the number of obstacles restarts.
  const size_t nobs = cur.obstacles.size();
  if (prev.obstacles.size() != nobs || obstacle_gps_.size() != nobs) {
    obstacle_gps_.clear();
    GpTransitionModel::Options o = options_.obstacle_gp;
    o.gp.window_size = M;
    for (size_t j = 0; j < nobs; ++j) {
      obstacle_gps_.push_back(std::make_unique<GpTransitionModel>(o));
    }
    obs_inputs_.assign(nobs, {});
    obs_targets_.assign(nobs, {});
    learning_active_ = false;
    if (pending_fit_) pending_fit_->stale = true;
    if (prev.obstacles.size() != nobs) return;
  }
  const bool increments = options_.obstacle_gp.learn_increments;
  std::vector<bool> pushed_obstacle(nobs, false);
  for (size_t j = 0; j < nobs; ++j) {
    const ObstacleState& a = prev.obstacles[j];
    const ObstacleState& b = cur.obstacles[j];
    if ((b.head<2>() - a.head<2>()).norm() > kObstacleJump) {
      obs_inputs_[j].clear();
      obs_targets_[j].clear();
      GpTransitionModel::Options o = options_.obstacle_gp;
      o.gp.window_size = M;
      obstacle_gps_[j] = std::make_unique<GpTransitionModel>(o);
      learning_active_ = false;
      if (pending_fit_) pending_fit_->stale = true;
      if (report)
        report->message += "obstacle " + std::to_string(j) + " jumped; ";
      continue;
    }
    ObstacleState target = increments ? ObstacleState(b - a) : b;
    if (increments) target[kPhi] = WrapAngle(target[kPhi]);
    obs_inputs_[j].push_back(a);
    obs_targets_[j].push_back(target);
    pushed_obstacle[j] = true;
    if (static_cast<int>(obs_inputs_[j].size()) > M) {
      obs_inputs_[j].pop_front();
      obs_targets_[j].pop_front();
    }
  }

  const bool full =
      static_cast<int>(ego_inputs_.size()) == M &&
      std::all_of(obs_inputs_.begin(), obs_inputs_.end(), [M](const auto& d) {
        return static_cast<int>(d.size()) == M;
      });
  if (full) ++stages_since_fit_;
  // The models a fit taken up or run at this stage learned hold this
  // stage's transition; those it leaves out slide on, as with one fit.
  bool slide_ego = true, slide_obstacles = true;
  // A fit that ran in the background is taken up at its stage, after the
  // windows took this stage's transition.
  if (pending_fit_ && --pending_fit_->stages_left <= 0) {
    const std::string models = pending_fit_->models;
    if (FinishPendingFit(full, report)) {
      slide_ego = !FitsEgo(models);
      slide_obstacles = !FitsObstacles(models);
    }
  }
  if (!full) return;

  const bool refit =
      options_.refit_every > 0 && stages_since_fit_ >= options_.refit_every;
  if ((!learning_active_ || refit) && !pending_fit_) {
    // First fill (or a scheduled refit): learn the hyperparameters.
    stages_since_fit_ = 0;
    if (options_.fit_delay == 0) {
      const std::string models = ModelsToFit();
      std::string message;
      learning_active_ = FitModels(CurrentWindows(), true, models,
                                   ego_gp_.get(), obstacle_gps_, &message);
      if (report) report->message += message;
      slide_ego = !FitsEgo(models);
      slide_obstacles = !FitsObstacles(models);
    } else {
      StartPendingFit(report);
    }
  }
  // Before the first fit is taken up there is nothing to slide.
  if (!learning_active_) return;
  // Slide the windows by the newest transition (O(M^2) each).
  GpFitReport r;
  bool ok = !slide_ego || ego_gp_->Push(xu.data(), g.data(), &r);
  for (size_t j = 0; ok && slide_obstacles && j < nobs; ++j) {
    if (!pushed_obstacle[j]) continue;
    ok = obstacle_gps_[j]->Push(obs_inputs_[j].back().data(),
                                obs_targets_[j].back().data(), &r);
  }
  if (!ok) {
    // Fall back to a full refit at the current hyperparameters.
    learning_active_ =
        RefitAfterFailedSlide(r.message, ego_gp_.get(), obstacle_gps_, report);
  }
}

std::string MpcController::ModelsToFit() const {
  // The first fit (or the one after the windows were reset) learns every
  // model; a scheduled refit the ones the options name.
  return learning_active_ ? options_.refit_models : "all";
}

bool MpcController::RefitAfterFailedSlide(
    const std::string& why, GpResidualModel* ego,
    const std::vector<std::unique_ptr<GpTransitionModel>>& obstacles,
    StageReport* report) const {
  std::string message = "window update failed (" + why + "), refitting; ";
  const bool ok =
      FitModels(CurrentWindows(), false, "all", ego, obstacles, &message);
  if (report) report->message += message;
  return ok;
}

MpcController::Windows MpcController::CurrentWindows() const {
  const int M = options_.window;
  Windows w;
  w.ego.inputs.resize(M, 6);
  w.ego.targets.resize(M, 4);
  for (int i = 0; i < M; ++i) {
    w.ego.inputs.row(i) = ego_inputs_[i].transpose();
    w.ego.targets.row(i) = ego_targets_[i].transpose();
  }
  w.obstacles.resize(obs_inputs_.size());
  for (size_t j = 0; j < obs_inputs_.size(); ++j) {
    GpDataset& d = w.obstacles[j];
    d.inputs.resize(M, 4);
    d.targets.resize(M, 4);
    for (int i = 0; i < M; ++i) {
      d.inputs.row(i) = obs_inputs_[j][i].transpose();
      d.targets.row(i) = obs_targets_[j][i].transpose();
    }
  }
  return w;
}

bool MpcController::FitModels(
    const Windows& windows, bool learn_hyperparameters,
    const std::string& models, GpResidualModel* ego,
    const std::vector<std::unique_ptr<GpTransitionModel>>& obstacles,
    std::string* message) {
  GpFitReport r;
  if (FitsEgo(models) && !ego->Fit(windows.ego, learn_hyperparameters, &r)) {
    *message += "ego GP fit failed: " + r.message + "; ";
    return false;
  }
  for (size_t j = 0; FitsObstacles(models) && j < obstacles.size(); ++j) {
    if (!obstacles[j]->Fit(windows.obstacles[j], learn_hyperparameters, &r)) {
      *message += "obstacle GP fit failed: " + r.message + "; ";
      return false;
    }
  }
  return true;
}

void MpcController::StartPendingFit(StageReport* report) {
  auto pending = std::make_unique<PendingFit>();
  pending->ego = ego_gp_->Clone();
  for (const auto& m : obstacle_gps_) pending->obstacles.push_back(m->Clone());
  pending->stages_left = options_.fit_delay;
  pending->models = ModelsToFit();
  PendingFit* p = pending.get();
  auto fit = [p, windows = CurrentWindows()] {
    return FitModels(windows, true, p->models, p->ego.get(), p->obstacles,
                     &p->message);
  };
  try {
    pending->fitted = std::async(std::launch::async, std::move(fit));
  } catch (const std::system_error& e) {
    // No thread to be had: the fit runs when it is due, within that stage.
    pending->fitted = std::async(std::launch::deferred, std::move(fit));
    if (report) {
      report->message += std::string("no thread for the hyperparameter fit (") +
                         e.what() + "); it runs when due; ";
    }
  }
  pending_fit_ = std::move(pending);
}

bool MpcController::FinishPendingFit(bool windows_full, StageReport* report) {
  std::unique_ptr<PendingFit> pending = std::move(pending_fit_);
  const bool fitted = pending->fitted.get();
  if (pending->stale || !windows_full) return false;
  if (!fitted) {
    if (report) report->message += pending->message;
    return false;
  }
  // Slide the models by the transitions that came since the fit started,
  // as the models of a fit within its stage have been since: so they end
  // up the same, to the bit, on the same history.
  const int M = options_.window;
  const int first = M - std::min(options_.fit_delay, M);
  // Only the models it learned are taken up; the others in use have slid
  // all along.
  const bool take_ego = FitsEgo(pending->models);
  const bool take_obstacles = FitsObstacles(pending->models);
  GpFitReport r;
  bool ok = true;
  for (int i = first; ok && take_ego && i < M; ++i) {
    ok = pending->ego->Push(ego_inputs_[i].data(), ego_targets_[i].data(), &r);
  }
  for (size_t j = 0; ok && take_obstacles && j < pending->obstacles.size();
       ++j) {
    for (int i = first; ok && i < M; ++i) {
      ok = pending->obstacles[j]->Push(obs_inputs_[j][i].data(),
                                       obs_targets_[j][i].data(), &r);
    }
  }
  // As for a failed window update: refit at the learned hyperparameters.
  if (!ok && !RefitAfterFailedSlide(r.message, pending->ego.get(),
                                    pending->obstacles, report)) {
    return false;
  }
  if (take_ego) ego_gp_ = std::move(pending->ego);
  if (take_obstacles) obstacle_gps_ = std::move(pending->obstacles);
  learning_active_ = true;
  return true;
}

bool MpcController::ForecastObstacles(const Observation& obs, bool learned,
                                      std::vector<ObstacleForecast>* out,
                                      std::string* error) const {
  const int K = options_.problem.horizon;
  out->assign(obs.obstacles.size(), ObstacleForecast());
  for (size_t j = 0; j < obs.obstacles.size(); ++j) {
    const ObstacleState& xi = obs.obstacles[j];
    ObstacleForecast& f = (*out)[j];
    if (learned) {
      if (!propagator_->ForecastObstacle(*obstacle_gps_[j], xi, K, &f, error)) {
        return false;
      }
      continue;
    }
    // Constant-velocity extrapolation, no uncertainty.
    f.means.resize(K + 1);
    f.covariances.assign(K + 1, StateMatrix::Zero());
    for (int k = 0; k <= K; ++k) {
      const double d = k * scenario_.ts * xi[kV];
      f.means[k] = xi;
      f.means[k][kX] += d * std::cos(xi[kPhi]);
      f.means[k][kY] += d * std::sin(xi[kPhi]);
    }
  }
  return true;
}

Input MpcController::Fallback(const Observation& obs, StageReport* report) {
  report->fallback = true;
  const int K = options_.problem.horizon;
  const Input prev =
      obs.last_input.allFinite() ? obs.last_input : Input::Zero();
  if (have_plan_ &&
      plan_age_ + 1 < std::min(K, options_.fallback_plan_stages + 1)) {
    ++plan_age_;
    const Input u(plan_controls_(plan_age_, 0), plan_controls_(plan_age_, 1));
    report->message +=
        "fallback: previous plan, stage " + std::to_string(plan_age_);
    return options_.problem.limits.Clamp(u, prev);
  }
  have_plan_ = false;
  report->message += "fallback: braking";
  return options_.problem.limits.Clamp(
      Input(-options_.problem.limits.max_accel, prev[kSteer]), prev);
}

Input MpcController::Compute(const std::vector<Observation>& history,
                             StageReport* report) {
  StageReport local;
  if (report == nullptr) report = &local;
  // The stage's wall time on every return, the fallbacks' included.
  const StageTimer stage_timer(&report->solve_time_s);
  const Observation& obs = history.back();
  const int K = options_.problem.horizon;
  if (!AllFinite(obs)) {
    report->message = "non-finite observation; ";
    return Fallback(obs, report);
  }
  if (!problem_ || !nominal_problem_) {
    report->message = "not reset (or the last Reset failed); ";
    return Fallback(obs, report);
  }
  if (options_.learning) {
    const StageTimer timer(&report->learn_time_s);
    Learn(history, report);
  }
  const bool learned = options_.learning && learning_active_;
  report->learning = learned;

  std::string error;
  MpcStage stage;
  stage.propagation.nominal = &nominal_;
  stage.propagation.residual = learned ? ego_gp_.get() : nullptr;
  stage.propagation.loss = loss_.get();
  stage.propagation.x0 = obs.ego;
  stage.propagation.horizon = K;
  bool forecast;
  {
    const StageTimer timer(&report->forecast_time_s);
    forecast =
        ForecastObstacles(obs, learned, &stage.propagation.obstacles, &error);
  }
  if (!forecast) {
    report->message += "obstacle forecast failed: " + error + "; ";
    return Fallback(obs, report);
  }
  stage.reference = reference_->Horizon(obs.ego, K);
  stage.previous_input = obs.last_input;
  stage.right_limit = scenario_.road.right_limit;
  stage.left_limit = scenario_.road.left_limit;
  stage.lane_centres.resize(K + 1);
  stage.lane_normals.resize(K + 1);
  for (int k = 0; k <= K; ++k) {
    // The corridor is linearised at the previous plan's means (shifted), or
    // at the reference before there is a plan.
    const Eigen::Vector2d at = static_cast<int>(last_means_.size()) == K + 1
                                   ? last_means_[std::min(k + 1, K)].head<2>()
                                   : stage.reference[k].head<2>();
    const Polyline::Projection p = reference_->path().Project(at);
    stage.lane_centres[k] = p.point;
    stage.lane_normals[k] = reference_->NormalAt(p.s);
  }
  MpcProblem& problem = learned ? *problem_ : *nominal_problem_;
  if (!problem.SetStage(stage, &error)) {
    report->message += error + "; ";
    return Fallback(obs, report);
  }

  // Warm start: the previous plan shifted by one stage.
  Eigen::VectorXd z = Eigen::VectorXd::Zero(2 * K);
  if (z_.size() == 2 * K) {
    z = z_;
    ShiftControls(&z);
  }
  if (warm_.multipliers.size() != problem.NumConstraints()) {
    warm_ = SolverWarmStart();
  } else if (options_.shift_multipliers) {
    problem.ShiftConstraintValues(&warm_.multipliers);
    // IPOPT's bound multipliers belong to the controls.
    for (Eigen::VectorXd* b :
         {&warm_.lower_bound_multipliers, &warm_.upper_bound_multipliers}) {
      if (b->size() == 2 * K) ShiftControls(b);
    }
  }
  const int propagations_before = problem.num_propagations();
  const int sensitivities_before =
      problem.num_propagations_with_sensitivities();
  SolverSummary summary;
  {
    const StageTimer timer(&report->solver_time_s);
    summary = solver_->Solve(problem, z.data(), &warm_);
  }
  report->evaluations = problem.num_propagations() - propagations_before;
  report->jacobian_evaluations =
      problem.num_propagations_with_sensitivities() - sensitivities_before;
  report->iterations = summary.iterations;
  report->evaluation_time_s = summary.evaluation_time_seconds;
  report->linear_solver_time_s = summary.linear_solver_time_seconds;
  report->termination = ToString(summary.termination);

  // Re-evaluate at the returned plan for its violation, risk and means.
  std::vector<double> c(problem.NumConstraints());
  Eigen::VectorXd r(problem.NumResiduals());
  const bool evaluated =
      z.allFinite() &&
      problem.Evaluate(z.data(), r.data(), nullptr, c.data(), nullptr);
  // Acceptance (see accept_violation): the risk constraints against
  // accept_violation, the lane rows against the lane violation the car
  // already has now (plus accept_violation).
  const int num_risk = problem.NumRiskConstraints();
  auto risk_violation = [num_risk](const std::vector<double>& values) {
    double v = 0.0;
    for (int i = 0; i < num_risk; ++i) v = std::max(v, values[i]);
    return v;
  };
  const double violation = risk_violation(c);
  double lane = 0.0;
  for (int i = num_risk; i < static_cast<int>(c.size()); ++i) {
    lane = std::max(lane, c[i]);
  }
  double lane_now = 0.0;
  if (options_.problem.lane_constraints) {
    const double lat =
        stage.lane_normals[0].dot(obs.ego.head<2>() - stage.lane_centres[0]);
    lane_now = std::max({0.0, lat - stage.left_limit, stage.right_limit - lat});
  }
  // At rest braking cannot change the lane violation, so the lane is no
  // reason to keep braking there; a way back into the corridor may have to
  // leave it further first.
  const bool at_rest = std::abs(obs.ego[kV]) < kRestSpeed;
  const bool lane_ok = at_rest || lane <= lane_now + options_.accept_violation;
  report->max_violation =
      evaluated ? std::max(violation, lane) : summary.max_violation;
  bool usable = evaluated &&
                summary.termination != SolverTermination::kFailed &&
                violation <= options_.accept_violation && lane_ok;
  report->infeasible =
      evaluated && (violation > options_.accept_violation || !lane_ok);
  if (!usable && evaluated && options_.accept_if_no_worse_than_braking &&
      summary.termination != SolverTermination::kFailed) {
    // The fallback's plan in the problem's variables: brake to a stop (no
    // reversing) with the steering held.
    Eigen::VectorXd brake = Eigen::VectorXd::Zero(2 * K);
    double v = obs.ego[kV];
    const double ts = scenario_.ts, a_max = options_.problem.limits.max_accel;
    for (int k = 0; k < K; ++k) {
      brake[2 * k] = std::clamp(-v / ts, -a_max, a_max);
      v += ts * brake[2 * k];
    }
    std::vector<double> cb(problem.NumConstraints());
    if (problem.Evaluate(brake.data(), r.data(), nullptr, cb.data(), nullptr)) {
      const double braking = risk_violation(cb);
      if (violation <= braking && lane_ok) {
        usable = true;
        report->message += "plan applied: violation " + Num(violation) +
                           " no worse than braking's " + Num(braking) + "; ";
      }
    }
    // Back to the plan, whose propagation is reported below.
    problem.Evaluate(z.data(), r.data(), nullptr, c.data(), nullptr);
  }

  Input u;
  if (usable) {
    z_ = z;
    have_plan_ = true;
    plan_age_ = 0;
    problem.Controls(z.data(), &plan_controls_, nullptr);
    u = Input(plan_controls_(0, 0), plan_controls_(0, 1));
    u = options_.problem.limits.Clamp(u, obs.last_input);
    last_means_.clear();
    for (const StagePrediction& s : problem.last_propagation().stages) {
      last_means_.push_back(s.mean);
    }
  } else {
    if (z.allFinite()) z_ = z;  // still the best warm start there is
    // The multipliers and penalty of a failed or infeasible solve would
    // start the next one ill-conditioned.
    warm_ = SolverWarmStart();
    report->message += "solve not usable (" + summary.BriefReport() + "); ";
    u = Fallback(obs, report);
  }

  // What the controller predicted, for logs and plots.
  if (evaluated) {
    for (const StagePrediction& s : problem.last_propagation().stages) {
      report->predicted_ego.push_back(s.mean);
    }
    report->predicted_risk = problem.last_risk();
  }
  for (const ObstacleForecast& f : stage.propagation.obstacles) {
    PredictedObstacle po;
    for (size_t k = 0; k < f.means.size(); ++k) {
      po.means.push_back(f.means[k].head<2>());
      po.covariances.push_back(f.covariances[k].topLeftCorner<2, 2>());
    }
    report->predicted_obstacles.push_back(po);
  }
  return u;
}

}  // namespace riskmpc
