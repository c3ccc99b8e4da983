// The learning MPC controller of the paper's Algorithm 1, for any
// propagation x risk x solver combination:
//
//   1. collect M transitions while a nominal MPC drives (nominal model,
//      obstacle extrapolated at constant velocity, deterministic constraint:
//      what the paper's code does before its window fills);
//   2. when the window first fills, fit the GP hyperparameters (ego residual
//      and obstacle motion), then slide the window by one transition per
//      stage (O(M^2)); optional refits every `refit_every` stages; with
//      `fit_delay` > 0 each fit runs on a thread of its own and its result is
//      taken up that many stages later;
//   3. forecast each obstacle over the horizon outside the optimizer;
//   4. solve the MPC problem warm-started from the shifted previous plan;
//   5. apply u_0 if the solve is usable, else the documented fallback: the
//      next input of the last accepted plan, else braking within the limits.
//
//   riskmpc::MpcController::Options options;   // dr-ut-mpc defaults
//   riskmpc::MpcController controller(options);
//   controller.Reset(scenario, &error);
//   riskmpc::Input u = controller.Compute(history, &report);
#ifndef RISKMPC_SOLVERS_MPC_CONTROLLER_H_
#define RISKMPC_SOLVERS_MPC_CONTROLLER_H_

#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "riskmpc/core/controller.h"
#include "riskmpc/core/kinematic_bicycle.h"
#include "riskmpc/core/reference_path.h"
#include "riskmpc/core/safety_loss.h"
#include "riskmpc/learning/gp_dataset.h"
#include "riskmpc/learning/gp_residual_model.h"
#include "riskmpc/learning/gp_transition_model.h"
#include "riskmpc/propagation/propagator.h"
#include "riskmpc/risk/risk_measure.h"
#include "riskmpc/solvers/mpc_problem.h"
#include "riskmpc/solvers/nlp_solver.h"

namespace riskmpc {

class MpcController final : public Controller {
 public:
  struct Options {
    std::string name = "dr-ut-mpc";
    std::string propagation = "ut";
    std::string risk = "dr_cvar_bound";
    std::string solver = "ceres_al";
    bool learning = true;  // false: nominal model only (Vanilla-MPC)
    int window = 50;       // M, transitions in the GP windows
    int refit_every = 0;   // re-learn hyperparameters every N stages; 0: once
    // Which models a scheduled refit learns anew: "all" (the default),
    // "ego" (the ego residual) or "obstacles". The others keep their
    // hyperparameters and the standardisation of their last fit, and go on
    // sliding; the first fit learns all. For a study of where refits act
    // (ablation --refit_models, docs/results.md).
    std::string refit_models = "all";
    // Stages (those that add a transition to the windows) a hyperparameter
    // fit, at the windows' filling and at each scheduled refit, has on a
    // thread of its own before its result is used.
    // Meanwhile the controller goes on: with the nominal MPC before the first
    // fit, with the hyperparameters it has at a refit. At the stage it is due
    // the fit is waited for if it has not ended, and its models, slid by the
    // transitions since, replace the controller's: on the same history they
    // are those a fit within its stage would have by then, to the bit. A
    // failed fit leaves the models as they were. So the closed loop does not
    // depend on the thread's speed, and the fit's time leaves the control
    // steps when the stages' period covers it. 0 (the presets): the fit runs
    // within its stage. With refits, refit_every must exceed it.
    int fit_delay = 0;
    // A plan whose risk-constraint violation is at most this is applied
    // [m^2 of safety loss]; 0.05 m^2 is 5 mm of distance at r = 5 m. Its
    // lane-corridor violation may exceed the one the car has now by at most
    // this much [m], and is not checked at rest (below 0.1 m/s): a car
    // already outside its corridor cannot get back within one stage, may
    // have to leave it further first, and holding its plans to the corridor
    // made a car stopped there brake for the rest of the run.
    double accept_violation = 0.05;
    // A plan above accept_violation is still applied when its risk
    // violation is no larger than that of braking to a stop (the fallback)
    // on the same problem: when no plan is safe by the model, braking is not
    // the safer choice by the same model. Off by default: it applies plans
    // the model predicts to violate the risk constraint (docs/results.md).
    bool accept_if_no_worse_than_braking = false;
    // After a failed solve the last accepted plan is followed for at most
    // this many stages; then the controller brakes. An old open-loop plan
    // ignores what the obstacle did since.
    int fallback_plan_stages = 3;
    // Shift the constraint multipliers carried from one solve to the next
    // by one stage, as the plan is: the constraint of stage k at this solve
    // is the one of stage k + 1 at the solve before (the last stage keeps
    // its own; the penalty carries over either way). Off by default: the
    // presets start each solve from the multipliers at the same index, as every
    // published closed loop does; on for a study (ablation --shift_multipliers,
    // docs/performance_notes.md).
    bool shift_multipliers = false;
    PropagatorOptions propagator;
    RiskOptions risk_options;
    NlpSolverOptions solver_options = DefaultSolverOptions();
    MpcProblemOptions problem;
    KinematicBicycleParams nominal;
    GpResidualModel::Options ego_gp;
    GpTransitionModel::Options obstacle_gp;
    bool IsValid(std::string* error) const;
    // The part of IsValid that checks fit_delay, refit_every and
    // refit_models, with a message that begins with the field's name
    // (MethodSettings makes it too).
    static bool IsValidFitSchedule(int fit_delay, int refit_every,
                                   const std::string& refit_models,
                                   std::string* error);
    static NlpSolverOptions DefaultSolverOptions();
  };

  explicit MpcController(Options options);
  ~MpcController() override;  // waits for a fit still running
  MpcController(const MpcController&) = delete;
  MpcController& operator=(const MpcController&) = delete;
  std::string name() const override { return options_.name; }
  bool Reset(const Scenario& scenario, std::string* error) override;
  Input Compute(const std::vector<Observation>& history,
                StageReport* report) override;

  bool learning_active() const { return learning_active_; }
  // The learned models, for inspection: the ego residual (null before
  // Reset) and one per obstacle (after the first observation of two).
  const GpResidualModel* ego_model() const { return ego_gp_.get(); }
  int num_obstacle_models() const {
    return static_cast<int>(obstacle_gps_.size());
  }
  const GpTransitionModel& obstacle_model(int j) const {
    return *obstacle_gps_[j];
  }
  const Options& options() const { return options_; }

 private:
  // The learning windows as datasets.
  struct Windows {
    GpDataset ego;
    std::vector<GpDataset> obstacles;
  };
  // A hyperparameter fit running on its own thread (fit_delay > 0).
  struct PendingFit;

  void Learn(const std::vector<Observation>& history, StageReport* report);
  Windows CurrentWindows() const;
  // Fits ego and obstacles[j] to the windows, those of them that `models`
  // names (Options::refit_models' values); on failure appends to *message
  // why and returns false.
  static bool FitModels(
      const Windows& windows, bool learn_hyperparameters,
      const std::string& models, GpResidualModel* ego,
      const std::vector<std::unique_ptr<GpTransitionModel>>& obstacles,
      std::string* message);
  // After a window update that failed (why): refits the models to the
  // current windows at their hyperparameters; the report says both.
  bool RefitAfterFailedSlide(
      const std::string& why, GpResidualModel* ego,
      const std::vector<std::unique_ptr<GpTransitionModel>>& obstacles,
      StageReport* report) const;
  // What the next hyperparameter fit learns (FitModels' `models`).
  std::string ModelsToFit() const;
  void StartPendingFit(StageReport* report);
  // Waits for the pending fit and, unless it failed or the windows were
  // reset since it started (or are not full), takes its models, slid by the
  // transitions since. True when it did.
  bool FinishPendingFit(bool windows_full, StageReport* report);
  bool ForecastObstacles(const Observation& obs, bool learned,
                         std::vector<ObstacleForecast>* out,
                         std::string* error) const;
  Input Fallback(const Observation& obs, StageReport* report);

  Options options_;
  KinematicBicycleModel nominal_;
  std::unique_ptr<SafetyLoss> loss_;
  std::unique_ptr<ReferencePath> reference_;
  Scenario scenario_;
  std::unique_ptr<Propagator> propagator_;
  std::unique_ptr<Propagator> nominal_propagator_;
  std::unique_ptr<RiskMeasure> risk_;
  std::unique_ptr<RiskMeasure> nominal_risk_;
  std::unique_ptr<NlpSolver> solver_;
  std::unique_ptr<MpcProblem> problem_;
  std::unique_ptr<MpcProblem> nominal_problem_;
  std::unique_ptr<GpResidualModel> ego_gp_;
  std::vector<std::unique_ptr<GpTransitionModel>> obstacle_gps_;

  // Sliding windows (oldest first), kept for hyperparameter refits.
  std::deque<Eigen::Matrix<double, 6, 1>> ego_inputs_;
  std::deque<EgoState> ego_targets_;
  std::vector<std::deque<ObstacleState>> obs_inputs_, obs_targets_;
  bool learning_active_ = false;
  int stages_since_fit_ = 0;
  std::unique_ptr<PendingFit> pending_fit_;

  Eigen::VectorXd z_;       // last plan (decision variables)
  bool have_plan_ = false;  // z_ was accepted
  int plan_age_ = 0;        // stages since the plan was accepted
  Eigen::MatrixX2d plan_controls_;
  SolverWarmStart warm_;
  std::vector<EgoState> last_means_;
};

}  // namespace riskmpc

#endif  // RISKMPC_SOLVERS_MPC_CONTROLLER_H_
