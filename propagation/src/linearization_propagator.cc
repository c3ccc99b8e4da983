// "linearization": the mean through F = f + mu^g, the covariance through its
// Jacobian, A Sigma A^T + diag(Sigma^g), and the loss to first order.
//
// Sensitivities need the derivative of A, i.e. second derivatives of the
// models; they come from central differences of the analytic Jacobians
// (internal::ValueAndJacobian), two extra Jacobian evaluations per varying
// input.
#include <cmath>
#include <memory>
#include <string>

#include "propagation_internal.h"
#include "riskmpc/propagation/propagator.h"

namespace riskmpc {
namespace {

using internal::EgoModels;
using internal::kVechCol;
using internal::kVechDim;
using internal::kVechRow;
using internal::ObstacleStage;

struct LinearizedEgoStage {
  EgoModels models;

  template <typename T>
  bool operator()(const T* s, const T* u, T* next) const {
    T xu[6], y[4], J[24], var[4];
    for (int i = 0; i < 4; ++i) xu[i] = s[i];
    xu[4] = u[0];
    xu[5] = u[1];
    const EgoModels& m = models;
    auto eval = [&m](const double* x, double* yd, double* jd) {
      return internal::EvalEgo(m, x, yd, jd, nullptr, nullptr);
    };
    if (!internal::ValueAndJacobian(eval, 6, 4, xu, y, J)) return false;
    // Residual variance at the mean, first order in (mu, u).
    if (!internal::EgoVariance(models, xu, var)) return false;
    T S[16], AS[16];
    internal::VechToFull(s + kStateDim, S);
    // AS = A Sigma, A = J(:, 0:4).
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) {
        T acc = J[r * 6 + 0] * S[0 * 4 + c];
        for (int q = 1; q < 4; ++q) acc += J[r * 6 + q] * S[q * 4 + c];
        AS[r * 4 + c] = acc;
      }
    }
    for (int r = 0; r < 4; ++r) next[r] = y[r];
    for (int q = 0; q < kVechDim; ++q) {
      const int a = kVechRow[q], b = kVechCol[q];
      T acc = AS[a * 4 + 0] * J[b * 6 + 0];
      for (int p = 1; p < 4; ++p) acc += AS[a * 4 + p] * J[b * 6 + p];
      if (a == b) acc += var[a];
      next[kStateDim + q] = acc;
    }
    return true;
  }
};

// First-order loss: l ~ l(mu_z) + g^T (z - mu_z), g the gradient at the
// means. Expressed as 17 samples l(mu_z) +- sqrt(8) g^T L_i over the columns
// of the block-diagonal factor of Sigma_z, with weight 1/16 each and 0 at the
// centre: their weighted mean is l(mu_z) and their variance g^T Sigma_z g.
struct LinearizedLoss {
  const DifferentiableModel* loss;
  const Eigen::VectorXd* weights;

  int num_samples() const { return 17; }
  const Eigen::VectorXd& mean_weights() const { return *weights; }
  const Eigen::VectorXd& cov_weights() const { return *weights; }

  template <typename T>
  bool operator()(const T* s, const ObstacleStage& ob, T* values) const {
    T S[16], L[16], z[8], l0[1], g[8];
    internal::VechToFull(s + kStateDim, S);
    internal::RepairedCholesky(4, S, L);
    for (int i = 0; i < 4; ++i) {
      z[i] = s[i];
      z[4 + i] = T(ob.mean[i]);
    }
    const DifferentiableModel* model = loss;
    auto eval = [model](const double* x, double* yd, double* jd) {
      return model->Evaluate(x, yd, jd);
    };
    if (!internal::ValueAndJacobian(eval, 8, 1, z, l0, g)) return false;
    const double c = std::sqrt(8.0);
    values[0] = l0[0];
    for (int i = 0; i < 4; ++i) {
      T dx = g[0] * L[0 * 4 + i];
      for (int r = 1; r < 4; ++r) dx += g[r] * L[r * 4 + i];
      T dxi = g[4] * ob.factor[0 * 4 + i];
      for (int r = 1; r < 4; ++r) dxi += g[4 + r] * ob.factor[r * 4 + i];
      values[1 + i] = l0[0] + c * dx;
      values[9 + i] = l0[0] - c * dx;
      values[5 + i] = l0[0] + c * dxi;
      values[13 + i] = l0[0] - c * dxi;
    }
    return true;
  }
};

class LinearizationPropagator final : public Propagator {
 public:
  explicit LinearizationPropagator(const PropagatorOptions&) {
    weights_.setConstant(17, 1.0 / 16.0);
    weights_[0] = 0.0;
  }

  std::string name() const override { return "linearization"; }

  bool Propagate(const PropagationProblem& problem,
                 const Eigen::MatrixX2d& controls, bool with_sensitivities,
                 Propagation* out, std::string* error) const override {
    LinearizedEgoStage stage{{problem.nominal, problem.residual}};
    LinearizedLoss loss{problem.loss, &weights_};
    return internal::PropagateMoments(stage, loss, problem, controls,
                                      with_sensitivities, out, error);
  }

  bool ForecastObstacle(const StochasticModel& transition,
                        const ObstacleState& xi0, int horizon,
                        ObstacleForecast* out,
                        std::string* error) const override {
    if (!internal::StartObstacleForecast(transition, xi0, horizon, out,
                                         error)) {
      return false;
    }
    for (int k = 0; k < horizon; ++k) {
      ObstacleState m;
      Eigen::Matrix<double, 4, 1> var;
      Eigen::Matrix<double, 4, 4, Eigen::RowMajor> A;
      if (!transition.Predict(out->means[k].data(), m.data(), var.data(),
                              A.data(), nullptr)) {
        return internal::ObstacleTransitionFailed(k, error);
      }
      StateMatrix P = A * out->covariances[k] * A.transpose();
      P.diagonal() += var;
      if (!internal::FinishObstacleStage(k, m, P, out, error)) return false;
    }
    return true;
  }

 private:
  Eigen::VectorXd weights_;
};

}  // namespace

std::unique_ptr<Propagator> NewLinearizationPropagator(
    const PropagatorOptions& options) {
  return std::make_unique<LinearizationPropagator>(options);
}

}  // namespace riskmpc
