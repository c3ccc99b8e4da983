// The MPC problem of the paper (eq. 11 with a tractable risk constraint),
// transcribed once as an NlpProblem that every solver plugin consumes.
//
// Decision variables, per stage k = 0..K-1: z = [a_k, d_delta_k]. The
// steering is delta_k = clip(delta_{k-1} + d_delta_k, +-max_steer), so the
// box bounds |a| <= 3 and |d delta| <= 0.05 and the saturation hold the
// paper's input limits exactly, never by penalty.
//
//   residuals  sqrt(Q) (mu_k - p_k), k = 1..K (terminal weight = Q)
//              sqrt(R) du_k,         k = 0..K-1
//              sqrt(tr(Q Sigma_k))   k = 1..K   (expected-cost option)
//   constraints rho(L_k^j) <= 0      k = 1..K, per obstacle j
//               right <= n_k^T (mu_k - c_k) <= left   (lane limits on the mean)
//
//   riskmpc::MpcProblem problem(*propagator, *risk, options);
//   problem.SetStage(stage);                 // x0, models, forecasts,
//   reference solver->Solve(problem, z.data(), &warm); riskmpc::Input u0 =
//   problem.FirstInput(z.data());
#ifndef RISKMPC_SOLVERS_MPC_PROBLEM_H_
#define RISKMPC_SOLVERS_MPC_PROBLEM_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "riskmpc/core/controller.h"
#include "riskmpc/core/types.h"
#include "riskmpc/propagation/propagator.h"
#include "riskmpc/risk/risk_measure.h"
#include "riskmpc/solvers/nlp_problem.h"

namespace riskmpc {

struct MpcProblemOptions {
  int horizon = 30;                                        // K
  Eigen::Vector4d q_diag = Eigen::Vector4d(1, 1, 0, 0.2);  // paper's Q
  Eigen::Vector2d r_diag = Eigen::Vector2d(1.5, 3.0);      // paper's R
  bool expected_cost = false;  // add tr(Q Sigma_k), as the paper's code does
  bool lane_constraints = true;
  InputLimits limits;
  bool IsValid(std::string* error) const;
};

// Everything that changes from one control step to the next.
struct MpcStage {
  PropagationProblem propagation;   // x0, models, loss, obstacle forecasts
  std::vector<EgoState> reference;  // p_k, k = 0..K
  Input previous_input = Input::Zero();
  // Lane limits as a linearised corridor: centre point c_k and unit left
  // normal n_k per stage k = 0..K, and the allowed offsets.
  std::vector<Eigen::Vector2d> lane_centres;
  std::vector<Eigen::Vector2d> lane_normals;
  double right_limit = -1e9;
  double left_limit = 1e9;
};

class MpcProblem final : public NlpProblem {
 public:
  MpcProblem(const Propagator& propagator, const RiskMeasure& risk,
             MpcProblemOptions options);

  // Checks sizes and finiteness; false with *error on bad input.
  bool SetStage(const MpcStage& stage, std::string* error);

  int NumVariables() const override { return 2 * options_.horizon; }
  int NumResiduals() const override;
  int NumConstraints() const override;
  // The constraints are the K x obstacles risk constraints (stage-major)
  // followed, with lane_constraints, by 2K lane-corridor ones.
  int NumRiskConstraints() const { return options_.horizon * num_obstacles(); }
  // Moves per-constraint values (a solve's multipliers) one stage earlier,
  // as the controller shifts its plan: stage k gets those of stage k + 1,
  // the last stage keeps its own. Values of any size but NumConstraints()
  // are left alone.
  void ShiftConstraintValues(Eigen::VectorXd* values) const;
  void Bounds(double* lower, double* upper) const override;
  bool Evaluate(const double* z, double* residuals, double* residual_jacobian,
                double* constraints,
                double* constraint_jacobian) const override;

  // Controls U (K x 2) from z, and d U / d z.
  void Controls(const double* z, Eigen::MatrixX2d* controls,
                Eigen::MatrixXd* jacobian) const;
  Input FirstInput(const double* z) const;
  // The propagation at the last evaluated z (for reports and plots).
  const Propagation& last_propagation() const { return propagation_; }
  // Risk values rho_k per stage (max over obstacles) at the last evaluation.
  const std::vector<double>& last_risk() const { return risk_values_; }
  // Number of propagations since construction (for benchmarks), and how
  // many of them computed sensitivities.
  int num_propagations() const { return num_propagations_; }
  int num_propagations_with_sensitivities() const {
    return num_propagations_with_sensitivities_;
  }
  const MpcProblemOptions& options() const { return options_; }
  int num_obstacles() const {
    return static_cast<int>(stage_.propagation.obstacles.size());
  }

 private:
  bool Propagate(const double* z, bool with_jacobians) const;
  // j_z = j_u dU/dz (row-major, rows x 2K) at the last propagated z.
  void ApplyControlsJacobian(const RowMatrix& j_u, double* j_z) const;

  const Propagator& propagator_;
  const RiskMeasure& risk_;
  MpcProblemOptions options_;
  MpcStage stage_;

  // Workspace, reused across evaluations.
  mutable Propagation propagation_;
  mutable Eigen::MatrixX2d controls_;
  mutable Eigen::MatrixXd controls_jacobian_;         // (2K) x (2K)
  mutable std::vector<unsigned char> steering_free_;  // K
  mutable Eigen::VectorXd cached_z_;
  mutable bool cached_valid_ = false;
  mutable bool cached_with_jacobians_ = false;
  mutable Eigen::VectorXd risk_gradient_;
  // The Jacobians with respect to U and one lane row's gradient: members,
  // so that an evaluation allocates nothing once the sizes are set.
  mutable RowMatrix residual_jacobian_u_, constraint_jacobian_u_;
  mutable Eigen::RowVectorXd lane_gradient_;
  mutable std::vector<double> risk_values_;
  mutable int num_propagations_ = 0;
  mutable int num_propagations_with_sensitivities_ = 0;
};

}  // namespace riskmpc

#endif  // RISKMPC_SOLVERS_MPC_PROBLEM_H_
