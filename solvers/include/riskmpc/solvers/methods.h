// Methods: named presets of the paper ("vanilla-mpc", "mean-mpc",
// "cvar-mpc", "dr-ut-mpc") and any combination "propagation/risk/solver"
// (e.g. "montecarlo/cvar_empirical/ceres_al"), turned into closed-loop
// controllers. "preset@solver" swaps the solver; a suffix ":N" on the solver
// sets its iteration budget per control step ("dr-ut-mpc@sqp:2", a
// real-time iteration of two SQP steps).
//
//   riskmpc::MethodSpec spec;
//   std::string error;
//   if (!riskmpc::ParseMethod("dr-ut-mpc", &spec, &error)) { ... }
//   spec.settings.theta = 0.5;  // a study's Wasserstein radius
//   std::unique_ptr<riskmpc::Controller> c =
//       riskmpc::CreateController(spec, &error);
#ifndef RISKMPC_SOLVERS_METHODS_H_
#define RISKMPC_SOLVERS_METHODS_H_

#include <memory>
#include <string>
#include <vector>

#include "riskmpc/core/controller.h"
#include "riskmpc/solvers/nlp_solver.h"

namespace riskmpc {

// How ceres_al and ceres_penalty configure Ceres, as a method carries it
// into its controller; each field sets the NlpSolverOptions field named
// beside it. The defaults are the presets'. The others give other iterates
// and are there for studies (ablation --no_ceres_line_search,
// --ceres_line_search_interpolation, --ceres_trust_region,
// --ceres_linear_solver; docs/performance_notes.md).
struct CeresSettings {
  bool line_search = true;  // ceres_line_search
  // ceres_line_search_interpolation: "cubic", "quadratic" or "bisection".
  std::string line_search_interpolation = "cubic";
  // trust_region: "levenberg_marquardt" or "dogleg".
  std::string trust_region = "levenberg_marquardt";
  // linear_solver: "dense_qr" or "dense_normal_cholesky".
  std::string linear_solver = "dense_qr";

  void ApplyTo(NlpSolverOptions* options) const;
  // False, with the solver options' message, for a name they do not know.
  bool IsValid(std::string* error) const;
};

// What a study may change for every method of a run, beside the method's
// name: one field per ablation flag (docs/ablation.md), carried by the
// ablation's options, its report and its shard files as one value. The
// defaults are the presets'.
struct MethodSettings {
  // The risk measures' confidence level and Wasserstein radius
  // (RiskOptions; docs/risk.md).
  double epsilon = 0.95;
  double theta = 0.1;
  // Floor on the lengthscales of the learned GPs (ego residual and
  // obstacles), in standardised input units; 0: none (the paper's fit).
  double min_lengthscale = 0.0;
  // The feature maps of the learned GPs (FeatureMapNames(), learning/
  // feature_map.h): the ego residual's over [x, y, phi, v, a, delta] and the
  // obstacles' over [x, y, phi, v]. The presets' are the paper's, "identity"
  // and "obstacle_xyv", which include where the car is; "ego_position_free"
  // and "obstacle_heading_trig" leave it out (ablation --ego_features,
  // --obstacle_features for a study).
  std::string ego_features = "identity";
  std::string obstacle_features = "obstacle_xyv";
  CeresSettings ceres;  // ceres_penalty and ceres_al
  // sqp's QP solver (NlpSolverOptions::sqp_qp_solver): the presets'
  // "dual_active_set", or "dual_active_set_cold" or "interior_point" for a
  // study (ablation --sqp_qp_solver).
  std::string sqp_qp_solver = NlpSolverOptions().sqp_qp_solver;
  // MpcController::Options::shift_multipliers (off in the presets; ablation
  // --shift_multipliers for a study).
  bool shift_multipliers = false;
  // MpcController::Options::fit_delay: stages each hyperparameter fit runs in
  // the background before the controller takes it up (0 in the presets: it
  // fits within the stage; ablation --fit_delay for a study).
  int fit_delay = 0;
  // MpcController::Options::refit_every: stages between hyperparameter
  // refits after the first fit (0 in the presets, the paper's: one fit;
  // ablation --refit_every for a study). Above fit_delay when set.
  int refit_every = 0;
  // MpcController::Options::refit_models: which models those refits learn
  // anew, "all" (the presets'), "ego" or "obstacles" (ablation
  // --refit_models for a study).
  std::string refit_models = "all";

  // False for a value out of range or a name the solvers do not know, with
  // a message that begins with the field's name ("epsilon: ...").
  bool IsValid(std::string* error) const;
};

struct MethodSpec {
  std::string name;         // as given: preset name or the combination
  std::string propagation;  // "ut", "linearization", "montecarlo", ...
  std::string risk;         // "mean", "cvar_moment", "dr_cvar_bound", ...
  std::string solver;       // "ceres_penalty", "ceres_al", "ipopt", ...
  // Solver iterations per control step; 0: the solver's default budget (6
  // for sqp, NlpSolverOptions::max_iterations of the closed loop otherwise).
  int max_iterations = 0;
  bool learning = true;  // GP models (false: nominal model only)
  // Threads of the GP hyperparameter fits when the windows fill
  // (HyperparameterFitOptions::num_threads of the ego and obstacle models).
  // Not a study setting: the closed loop is the same to the bit for any
  // value; only the time of the step that fits changes.
  int learning_threads = 1;
  // The presets' unless a study sets them; ParseMethod leaves them at the
  // defaults.
  MethodSettings settings;
};

// Accepts a preset name, "preset@solver" or "propagation/risk/solver", the
// solver optionally with ":N" (N >= 1 iterations per step); checks every part
// against its registry. On failure returns false with a message naming the
// unknown part and listing the known names.
bool ParseMethod(const std::string& text, MethodSpec* spec, std::string* error);
std::unique_ptr<Controller> CreateController(const MethodSpec& spec,
                                             std::string* error);
std::vector<std::string> PresetNames();

}  // namespace riskmpc

#endif  // RISKMPC_SOLVERS_METHODS_H_
