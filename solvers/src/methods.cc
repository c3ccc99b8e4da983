#include "riskmpc/solvers/methods.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "riskmpc/core/path_follower.h"
#include "riskmpc/learning/gp_residual_model.h"
#include "riskmpc/learning/gp_transition_model.h"
#include "riskmpc/propagation/propagator.h"
#include "riskmpc/risk/risk_measure.h"
#include "riskmpc/solvers/mpc_controller.h"
#include "riskmpc/solvers/nlp_solver.h"

namespace riskmpc {
namespace {

struct Preset {
  const char* name;
  const char* propagation;
  const char* risk;
  bool learning;
};

// The paper's four methods (Sec. V-A), all solved with ceres_al by default.
constexpr Preset kPresets[] = {
    {"vanilla-mpc", "ut", "mean", false},
    {"mean-mpc", "ut", "mean", true},
    {"cvar-mpc", "ut", "cvar_moment", true},
    {"dr-ut-mpc", "ut", "dr_cvar_bound", true},
};
// ceres_al, not sqp: run on all four scenarios (20 seeds), the sqp loop (6
// iterations per stage) is two to six times faster per step, but its
// risk-aware methods keep a much smaller distance on all four and collide
// more often on two or three (docs/results.md, "Solvers in the loop").
constexpr const char* kDefaultSolver = "ceres_al";

// Per-stage iteration budget of the closed loop. An sqp iteration is one
// evaluation with Jacobians, a QP and a line search (a real-time iteration
// of 6); a Ceres or IPOPT iteration is a single trust-region or barrier step.
int StageIterationBudget(const std::string& solver) {
  return solver == "sqp"
             ? 6
             : MpcController::Options::DefaultSolverOptions().max_iterations;
}

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

bool Known(const std::vector<std::string>& names, const std::string& n) {
  return std::find(names.begin(), names.end(), n) != names.end();
}

// Splits "solver:N" into the solver and N >= 1 (0 when there is no suffix).
bool SplitBudget(const std::string text, std::string* solver, int* budget,
                 std::string* error) {  // text by value: solver may alias it
  *budget = 0;
  const size_t colon = text.find(':');
  *solver = text.substr(0, colon);
  if (colon == std::string::npos) return true;
  const std::string n = text.substr(colon + 1);
  const bool digits = !n.empty() && n.size() <= 6 &&
                      std::all_of(n.begin(), n.end(),
                                  [](char c) { return c >= '0' && c <= '9'; });
  if (digits) *budget = std::stoi(n);
  if (*budget < 1) {
    if (error) {
      *error = "bad iteration budget '" + n + "' in solver '" + text +
               "'; expected solver:N with N >= 1";
    }
    return false;
  }
  return true;
}

}  // namespace

std::vector<std::string> PresetNames() {
  std::vector<std::string> names;
  for (const Preset& p : kPresets) names.push_back(p.name);
  names.push_back("path-follower");
  return names;
}

bool ParseMethod(const std::string& text, MethodSpec* spec,
                 std::string* error) {
  *spec = MethodSpec();
  spec->name = text;
  if (text == "path-follower") {
    spec->learning = false;
    return true;
  }
  // "preset" or "preset@solver".
  std::string base = text, solver = kDefaultSolver;
  const size_t at = text.find('@');
  if (at != std::string::npos) {
    base = text.substr(0, at);
    solver = text.substr(at + 1);
  }
  for (const Preset& p : kPresets) {
    if (base == p.name) {
      spec->propagation = p.propagation;
      spec->risk = p.risk;
      spec->learning = p.learning;
      if (!SplitBudget(solver, &solver, &spec->max_iterations, error)) {
        return false;
      }
      spec->solver = solver;
      if (!Known(NlpSolverNames(), solver)) {
        if (error)
          *error = "unknown solver '" + solver + "' in method '" + text +
                   "'; known: " + Join(NlpSolverNames());
        return false;
      }
      return true;
    }
  }
  // "propagation/risk/solver".
  std::vector<std::string> parts;
  std::stringstream ss(text);
  for (std::string part; std::getline(ss, part, '/');) parts.push_back(part);
  int budget = 0;
  if (parts.size() == 3 && !SplitBudget(parts[2], &parts[2], &budget, error)) {
    return false;
  }
  if (parts.size() != 3) {
    if (error) {
      *error = "unknown method '" + text + "'; a method is a preset (" +
               Join(PresetNames()) +
               ", optionally preset@solver) or "
               "propagation/risk/solver";
    }
    return false;
  }
  const struct {
    const char* what;
    std::vector<std::string> names;
  } checks[] = {{"propagator", PropagatorNames()},
                {"risk measure", RiskMeasureNames()},
                {"solver", NlpSolverNames()}};
  for (int i = 0; i < 3; ++i) {
    if (!Known(checks[i].names, parts[i])) {
      if (error) {
        *error = "unknown " + std::string(checks[i].what) + " '" + parts[i] +
                 "' in method '" + text + "'; known: " + Join(checks[i].names);
      }
      return false;
    }
  }
  spec->propagation = parts[0];
  spec->risk = parts[1];
  spec->solver = parts[2];
  spec->max_iterations = budget;
  spec->learning = true;
  return true;
}

void CeresSettings::ApplyTo(NlpSolverOptions* options) const {
  options->ceres_line_search = line_search;
  options->ceres_line_search_interpolation = line_search_interpolation;
  options->trust_region = trust_region;
  options->linear_solver = linear_solver;
}

bool CeresSettings::IsValid(std::string* error) const {
  NlpSolverOptions options;
  ApplyTo(&options);
  return options.IsValid(error);
}

bool MethodSettings::IsValid(std::string* error) const {
  auto fail = [error](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  // The risk measures' own checks, one field at a time so that the message
  // names it.
  RiskOptions risk;
  risk.epsilon = epsilon;
  std::string why;
  if (!risk.IsValid(&why)) return fail("epsilon: " + why);
  risk = RiskOptions();
  risk.theta = theta;
  if (!risk.IsValid(&why)) return fail("theta: " + why);
  if (!(min_lengthscale >= 0.0) || !std::isfinite(min_lengthscale)) {
    return fail("min_lengthscale must be finite and >= 0, got " +
                std::to_string(min_lengthscale));
  }
  // The models' own checks know the names and which inputs each map takes.
  GpResidualModel::Options ego;
  ego.feature_map = ego_features;
  if (!ego.IsValid(&why)) return fail("ego_features: " + why);
  GpTransitionModel::Options obstacle;
  obstacle.feature_map = obstacle_features;
  if (!obstacle.IsValid(&why)) return fail("obstacle_features: " + why);
  if (!ceres.IsValid(&why)) return fail("ceres: " + why);
  NlpSolverOptions solver_options;
  solver_options.sqp_qp_solver = sqp_qp_solver;
  if (!solver_options.IsValid(&why)) return fail("sqp_qp_solver: " + why);
  // The controller's own check, whose message begins with the field's name.
  return MpcController::Options::IsValidFitSchedule(fit_delay, refit_every,
                                                    refit_models, error);
}

std::unique_ptr<Controller> CreateController(const MethodSpec& spec,
                                             std::string* error) {
  if (spec.name == "path-follower") return std::make_unique<PathFollower>();
  MpcController::Options o;
  o.name = spec.name;
  o.propagation = spec.propagation;
  o.risk = spec.risk;
  o.solver = spec.solver;
  o.solver_options.max_iterations = spec.max_iterations > 0
                                        ? spec.max_iterations
                                        : StageIterationBudget(spec.solver);
  const MethodSettings& settings = spec.settings;
  settings.ceres.ApplyTo(&o.solver_options);
  o.solver_options.sqp_qp_solver = settings.sqp_qp_solver;
  o.shift_multipliers = settings.shift_multipliers;
  o.fit_delay = settings.fit_delay;
  o.refit_every = settings.refit_every;
  o.refit_models = settings.refit_models;
  o.learning = spec.learning;
  o.ego_gp.feature_map = settings.ego_features;
  o.obstacle_gp.feature_map = settings.obstacle_features;
  o.ego_gp.hyperparameter_fit.min_lengthscale = settings.min_lengthscale;
  o.obstacle_gp.hyperparameter_fit.min_lengthscale = settings.min_lengthscale;
  o.ego_gp.hyperparameter_fit.num_threads = spec.learning_threads;
  o.obstacle_gp.hyperparameter_fit.num_threads = spec.learning_threads;
  o.risk_options.epsilon = settings.epsilon;
  o.risk_options.theta = settings.theta;
  if (!o.IsValid(error)) return nullptr;
  return std::make_unique<MpcController>(o);
}

}  // namespace riskmpc
