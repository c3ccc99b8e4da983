#include "riskmpc/solvers/mpc_problem.h"

#include <algorithm>
#include <cmath>

namespace riskmpc {

bool MpcProblemOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = "MpcProblemOptions." + m;
    return false;
  };
  if (horizon < 1)
    return fail("horizon must be >= 1, got " + std::to_string(horizon));
  if ((q_diag.array() < 0.0).any() || !q_diag.allFinite()) {
    return fail("q_diag entries must be finite and >= 0");
  }
  if ((r_diag.array() < 0.0).any() || !r_diag.allFinite()) {
    return fail("r_diag entries must be finite and >= 0");
  }
  return limits.IsValid(error);
}

MpcProblem::MpcProblem(const Propagator& propagator, const RiskMeasure& risk,
                       MpcProblemOptions options)
    : propagator_(propagator), risk_(risk), options_(options) {
  const int n = 2 * options_.horizon;
  controls_.resize(options_.horizon, 2);
  controls_jacobian_.setZero(n, n);
  cached_z_.resize(n);
}

bool MpcProblem::SetStage(const MpcStage& stage, std::string* error) {
  const int K = options_.horizon;
  auto fail = [&](const std::string& m) {
    if (error) *error = "MpcStage: " + m;
    return false;
  };
  if (static_cast<int>(stage.reference.size()) != K + 1) {
    return fail("reference has " + std::to_string(stage.reference.size()) +
                " states, expected K + 1 = " + std::to_string(K + 1));
  }
  for (const EgoState& p : stage.reference) {
    if (!p.allFinite()) return fail("non-finite reference state");
  }
  if (!stage.propagation.x0.allFinite())
    return fail("non-finite initial state");
  if (!stage.previous_input.allFinite())
    return fail("non-finite previous input");
  if (stage.propagation.nominal == nullptr ||
      stage.propagation.loss == nullptr) {
    return fail("nominal model and loss are required");
  }
  if (stage.propagation.horizon != K) {
    return fail("propagation horizon " +
                std::to_string(stage.propagation.horizon) +
                " differs from the MPC horizon " + std::to_string(K));
  }
  for (const ObstacleForecast& f : stage.propagation.obstacles) {
    if (f.horizon() < K)
      return fail("obstacle forecast shorter than the horizon");
    for (const ObstacleState& m : f.means) {
      if (!m.allFinite()) return fail("non-finite obstacle forecast");
    }
  }
  if (options_.lane_constraints &&
      (static_cast<int>(stage.lane_centres.size()) != K + 1 ||
       static_cast<int>(stage.lane_normals.size()) != K + 1)) {
    return fail("lane corridor needs K + 1 centres and normals");
  }
  stage_ = stage;
  cached_valid_ = false;
  risk_values_.assign(K, 0.0);
  return true;
}

int MpcProblem::NumResiduals() const {
  const int K = options_.horizon;
  const int nq = static_cast<int>((options_.q_diag.array() > 0.0).count());
  return K * nq + 2 * K + (options_.expected_cost ? K : 0);
}

int MpcProblem::NumConstraints() const {
  const int K = options_.horizon;
  return K * num_obstacles() + (options_.lane_constraints ? 2 * K : 0);
}

void MpcProblem::ShiftConstraintValues(Eigen::VectorXd* values) const {
  if (values->size() != NumConstraints()) return;
  const int K = options_.horizon;
  // Each block is stage-major with `width` rows per stage.
  auto shift = [&](int offset, int width) {
    for (int k = 0; k + 1 < K; ++k) {
      values->segment(offset + k * width, width) =
          values->segment(offset + (k + 1) * width, width);
    }
  };
  shift(0, num_obstacles());
  if (options_.lane_constraints) shift(NumRiskConstraints(), 2);
}

void MpcProblem::Bounds(double* lower, double* upper) const {
  for (int k = 0; k < options_.horizon; ++k) {
    lower[2 * k] = -options_.limits.max_accel;
    upper[2 * k] = options_.limits.max_accel;
    lower[2 * k + 1] = -options_.limits.max_steer_rate;
    upper[2 * k + 1] = options_.limits.max_steer_rate;
  }
}

void MpcProblem::Controls(const double* z, Eigen::MatrixX2d* controls,
                          Eigen::MatrixXd* jacobian) const {
  const int K = options_.horizon;
  const double max_steer = options_.limits.max_steer;
  controls->resize(K, 2);
  if (jacobian) jacobian->setZero(2 * K, 2 * K);
  double delta = stage_.previous_input[kSteer];
  for (int k = 0; k < K; ++k) {
    (*controls)(k, 0) = z[2 * k];
    const double raw = delta + z[2 * k + 1];
    const bool saturated = raw > max_steer || raw < -max_steer;
    delta = std::clamp(raw, -max_steer, max_steer);
    (*controls)(k, 1) = delta;
    if (jacobian) {
      (*jacobian)(2 * k, 2 * k) = 1.0;
      if (!saturated) {
        if (k > 0) {
          jacobian->row(2 * k + 1).head(2 * k) =
              jacobian->row(2 * k - 1).head(2 * k);
        }
        (*jacobian)(2 * k + 1, 2 * k + 1) = 1.0;
      }
    }
  }
}

Input MpcProblem::FirstInput(const double* z) const {
  Eigen::MatrixX2d u;
  Controls(z, &u, nullptr);
  return Input(u(0, 0), u(0, 1));
}

void MpcProblem::ApplyControlsJacobian(const RowMatrix& j_u,
                                       double* j_z) const {
  // dU/dz is the identity on the accelerations and, on the steering,
  // d delta_k / d z_j = 1 while no stage in j..k saturates: the product is a
  // suffix sum per run of free stages, O(rows K) instead of a dense
  // O(rows K^2) product (most of an evaluation's linear algebra). Row by
  // row: both matrices are row-major (column by column, every access was a
  // stride of 2K doubles).
  const int K = options_.horizon, rows = static_cast<int>(j_u.rows());
  steering_free_.resize(K);
  for (int k = 0; k < K; ++k) {
    steering_free_[k] = controls_jacobian_(2 * k + 1, 2 * k + 1) != 0.0;
  }
  for (int r = 0; r < rows; ++r) {
    const double* in = j_u.row(r).data();
    double* out = j_z + static_cast<Eigen::Index>(r) * 2 * K;
    double suffix = 0.0;
    for (int k = K - 1; k >= 0; --k) {
      out[2 * k] = in[2 * k];
      if (steering_free_[k]) {
        suffix += in[2 * k + 1];
      } else {
        suffix = 0.0;  // saturated: delta_k does not depend on z
      }
      out[2 * k + 1] = suffix;
    }
  }
}

bool MpcProblem::Propagate(const double* z, bool with_jacobians) const {
  const int n = NumVariables();
  Eigen::Map<const Eigen::VectorXd> zv(z, n);
  if (cached_valid_ && (cached_with_jacobians_ || !with_jacobians) &&
      zv == cached_z_) {
    return true;
  }
  cached_valid_ = false;
  if (!zv.allFinite()) return false;
  Controls(z, &controls_, with_jacobians ? &controls_jacobian_ : nullptr);
  std::string error;
  ++num_propagations_;
  if (with_jacobians) ++num_propagations_with_sensitivities_;
  if (!propagator_.Propagate(stage_.propagation, controls_, with_jacobians,
                             &propagation_, &error)) {
    return false;
  }
  cached_z_ = zv;
  cached_valid_ = true;
  cached_with_jacobians_ = with_jacobians;
  return true;
}

bool MpcProblem::Evaluate(const double* z, double* residuals,
                          double* residual_jacobian, double* constraints,
                          double* constraint_jacobian) const {
  const int K = options_.horizon;
  const int n = NumVariables();
  const bool jac =
      residual_jacobian != nullptr || constraint_jacobian != nullptr;
  if (!Propagate(z, jac)) return false;
  const std::vector<StagePrediction>& st = propagation_.stages;
  if (static_cast<int>(st.size()) != K + 1) return false;

  // Jacobians are assembled with respect to U, then mapped by dU/dz.
  RowMatrix& jr_u = residual_jacobian_u_;
  RowMatrix& jc_u = constraint_jacobian_u_;
  if (residual_jacobian) jr_u.setZero(NumResiduals(), n);
  if (constraint_jacobian) jc_u.setZero(NumConstraints(), n);

  if (residuals != nullptr || residual_jacobian != nullptr) {
    int row = 0;
    for (int k = 1; k <= K; ++k) {
      const Eigen::Vector4d e = st[k].mean - stage_.reference[k];
      for (int i = 0; i < 4; ++i) {
        if (!(options_.q_diag[i] > 0.0)) continue;
        const double w = std::sqrt(options_.q_diag[i]);
        if (residuals) residuals[row] = w * e[i];
        if (residual_jacobian) jr_u.row(row) = w * st[k].mean_jacobian.row(i);
        ++row;
      }
    }
    for (int k = 0; k < K; ++k) {
      for (int i = 0; i < 2; ++i) {
        const double w = std::sqrt(options_.r_diag[i]);
        const double prev =
            k == 0 ? stage_.previous_input[i] : controls_(k - 1, i);
        if (residuals) residuals[row] = w * (controls_(k, i) - prev);
        if (residual_jacobian) {
          jr_u(row, 2 * k + i) += w;
          if (k > 0) jr_u(row, 2 * (k - 1) + i) -= w;
        }
        ++row;
      }
    }
    if (options_.expected_cost) {
      for (int k = 1; k <= K; ++k) {
        double tr = 0.0;
        for (int i = 0; i < 4; ++i)
          tr += options_.q_diag[i] * st[k].covariance(i, i);
        const double r = std::sqrt(std::max(tr, 0.0) + 1e-12);
        if (residuals) residuals[row] = r;
        if (residual_jacobian && st[k].covariance_jacobian.rows() == 16) {
          for (int i = 0; i < 4; ++i) {
            jr_u.row(row) += options_.q_diag[i] / (2.0 * r) *
                             st[k].covariance_jacobian.row(i * 4 + i);
          }
        }
        ++row;
      }
    }
  }

  if (constraints != nullptr || constraint_jacobian != nullptr) {
    int row = 0;
    const int nobs = num_obstacles();
    for (int k = 1; k <= K; ++k) {
      double worst = -1e300;
      for (int j = 0; j < nobs; ++j) {
        const LossSamples& ls = st[k].losses[j];
        const double rho =
            risk_.Evaluate(ls, constraint_jacobian ? &risk_gradient_ : nullptr);
        if (!std::isfinite(rho)) return false;
        worst = std::max(worst, rho);
        if (constraints) constraints[row] = rho;
        if (constraint_jacobian) {
          // noalias: into the row itself, not through a temporary.
          jc_u.row(row).noalias() =
              risk_gradient_.transpose() * st[k].loss_jacobians[j];
        }
        ++row;
      }
      risk_values_[k - 1] = nobs > 0 ? worst : 0.0;
    }
    if (options_.lane_constraints) {
      for (int k = 1; k <= K; ++k) {
        const Eigen::Vector2d& nk = stage_.lane_normals[k];
        const double lat =
            nk.dot(st[k].mean.head<2>() - stage_.lane_centres[k]);
        if (constraints) {
          constraints[row] = lat - stage_.left_limit;
          constraints[row + 1] = stage_.right_limit - lat;
        }
        if (constraint_jacobian) {
          Eigen::RowVectorXd& g = lane_gradient_;
          g = nk.x() * st[k].mean_jacobian.row(0) +
              nk.y() * st[k].mean_jacobian.row(1);
          jc_u.row(row) = g;
          jc_u.row(row + 1) = -g;
        }
        row += 2;
      }
    }
  }

  if (residual_jacobian) ApplyControlsJacobian(jr_u, residual_jacobian);
  if (constraint_jacobian && NumConstraints() > 0) {
    ApplyControlsJacobian(jc_u, constraint_jacobian);
  }
  if (residuals) {
    for (int i = 0; i < NumResiduals(); ++i) {
      if (!std::isfinite(residuals[i])) return false;
    }
  }
  return true;
}

}  // namespace riskmpc
