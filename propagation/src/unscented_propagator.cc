// "ut": the unscented transform along the horizon (paper eqs. 5-8) and over
// the joint state z = [x, xi] for the loss (eqs. 12-13).
#include <cmath>
#include <memory>
#include <string>

#include "propagation_internal.h"
#include "riskmpc/propagation/propagator.h"
#include "riskmpc/propagation/unscented_transform.h"

namespace riskmpc {
namespace {

using internal::EgoModels;
using internal::IsFixedZero;
using internal::kVechCol;
using internal::kVechDim;
using internal::kVechRow;
using internal::ObstacleStage;

// (mu_k, Sigma_k, u_k) -> (mu_{k+1}, Sigma_{k+1}) by eqs. (5)-(8).
struct UtEgoStage {
  EgoModels models;
  const UnscentedTransform* ut;  // n = 4

  template <typename T>
  bool operator()(const T* s, const T* u, T* next) const {
    T S[16], L[16];
    internal::VechToFull(s + kStateDim, S);
    internal::RepairedCholesky(4, S, L);
    const double c = ut->spread();
    const double* wm = ut->mean_weights().data();
    const double* wc = ut->cov_weights().data();
    T Y[9][4], var[4], xu[6];
    for (int i = 0; i < 4; ++i) xu[i] = s[i];
    xu[4] = u[0];
    xu[5] = u[1];
    // Point 0 is the mean, where eq. (8) takes the residual variance.
    if (!internal::EgoMean(models, xu, Y[0], var)) return false;
    for (int i = 0; i < 4; ++i) {
      bool zero = true;
      for (int r = i; r < 4; ++r) zero = zero && IsFixedZero(L[r * 4 + i]);
      if (zero) {
        // Both points coincide with the mean: reuse its image.
        for (int r = 0; r < 4; ++r) Y[1 + i][r] = Y[5 + i][r] = Y[0][r];
        continue;
      }
      for (int sign = 0; sign < 2; ++sign) {
        for (int r = 0; r < 4; ++r) {
          const T d = c * L[r * 4 + i];
          xu[r] = sign == 0 ? s[r] + d : s[r] - d;
        }
        if (!internal::EgoMean(models, xu, Y[1 + i + 4 * sign],
                               static_cast<T*>(nullptr))) {
          return false;
        }
      }
    }
    // Weighted sums relative to point 0 (the weights sum to one): exact
    // when all points coincide, and less cancellation for small alpha.
    T mean[4];
    for (int r = 0; r < 4; ++r) {
      mean[r] = Y[0][r];
      for (int p = 1; p < 9; ++p) mean[r] += wm[p] * (Y[p][r] - Y[0][r]);
      next[r] = mean[r];
    }
    T D[9][4];
    for (int p = 0; p < 9; ++p) {
      for (int r = 0; r < 4; ++r) D[p][r] = Y[p][r] - mean[r];
    }
    for (int q = 0; q < kVechDim; ++q) {
      const int a = kVechRow[q], b = kVechCol[q];
      T acc = wc[0] * D[0][a] * D[0][b];
      for (int p = 1; p < 9; ++p) acc += wc[p] * D[p][a] * D[p][b];
      if (a == b) acc += var[a];
      next[kStateDim + q] = acc;
    }
    return true;
  }
};

// Joint loss points over z = [x, xi] with Sigma_z = diag(Sigma_x, Sigma_xi):
// point 0 at the means, points 1..8 along +columns of the block-diagonal
// factor, 9..16 along -columns, all with the n = 8 weights.
struct UtLoss {
  const DifferentiableModel* loss;
  const UnscentedTransform* ut;  // n = 8

  int num_samples() const { return 17; }
  const Eigen::VectorXd& mean_weights() const { return ut->mean_weights(); }
  const Eigen::VectorXd& cov_weights() const { return ut->cov_weights(); }

  template <typename T>
  bool operator()(const T* s, const ObstacleStage& ob, T* values) const {
    ModelToFunctor<1, 8> l(*loss);
    T S[16], L[16], z[8];
    internal::VechToFull(s + kStateDim, S);
    internal::RepairedCholesky(4, S, L);
    const double c = ut->spread();
    for (int i = 0; i < 4; ++i) {
      z[i] = s[i];
      z[4 + i] = T(ob.mean[i]);
    }
    if (!l(z, &values[0])) return false;
    for (int i = 0; i < 4; ++i) {
      bool zero = true;
      for (int r = i; r < 4; ++r) zero = zero && IsFixedZero(L[r * 4 + i]);
      if (zero) {
        values[1 + i] = values[9 + i] = values[0];
        continue;
      }
      for (int sign = 0; sign < 2; ++sign) {
        for (int r = 0; r < 4; ++r) {
          const T d = c * L[r * 4 + i];
          z[r] = sign == 0 ? s[r] + d : s[r] - d;
        }
        if (!l(z, &values[1 + i + 8 * sign])) return false;
      }
      for (int r = 0; r < 4; ++r) z[r] = s[r];
    }
    for (int i = 0; i < 4; ++i) {
      bool zero = true;
      for (int r = i; r < 4; ++r) zero = zero && ob.factor[r * 4 + i] == 0.0;
      if (zero) {
        values[5 + i] = values[13 + i] = values[0];
        continue;
      }
      for (int sign = 0; sign < 2; ++sign) {
        for (int r = 0; r < 4; ++r) {
          const double d = c * ob.factor[r * 4 + i];
          z[4 + r] = T(sign == 0 ? ob.mean[r] + d : ob.mean[r] - d);
        }
        if (!l(z, &values[5 + i + 8 * sign])) return false;
      }
      for (int r = 0; r < 4; ++r) z[4 + r] = T(ob.mean[r]);
    }
    return true;
  }
};

class UnscentedPropagator final : public Propagator {
 public:
  explicit UnscentedPropagator(const PropagatorOptions& options) {
    const UnscentedTransform::Options o =
        internal::UnscentedOptionsFrom(options);
    // Options were validated by CreatePropagator for n = 4 and n = 8.
    UnscentedTransform::Create(4, o, &ut4_, nullptr);
    UnscentedTransform::Create(8, o, &ut8_, nullptr);
  }

  std::string name() const override { return "ut"; }

  bool Propagate(const PropagationProblem& problem,
                 const Eigen::MatrixX2d& controls, bool with_sensitivities,
                 Propagation* out, std::string* error) const override {
    UtEgoStage stage{{problem.nominal, problem.residual}, &ut4_};
    UtLoss loss{problem.loss, &ut8_};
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
    const double c = ut4_.spread();
    const Eigen::VectorXd& wm = ut4_.mean_weights();
    const Eigen::VectorXd& wc = ut4_.cov_weights();
    for (int k = 0; k < horizon; ++k) {
      const ObstacleState& mu = out->means[k];
      double S[16], L[16];
      for (int r = 0; r < 4; ++r) {
        for (int q = 0; q < 4; ++q) S[r * 4 + q] = out->covariances[k](r, q);
      }
      internal::RepairedCholesky(4, S, L);
      // Every sigma point moves through the transition itself (so the
      // covariance carries over); the noise variance is taken at the mean.
      Eigen::Matrix<double, 4, 9> Y;
      double var[4];
      if (!transition.Predict(mu.data(), Y.col(0).data(), var, nullptr,
                              nullptr)) {
        return internal::ObstacleTransitionFailed(k, error);
      }
      for (int i = 0; i < 4; ++i) {
        for (int sign = 0; sign < 2; ++sign) {
          ObstacleState x = mu;
          for (int r = 0; r < 4; ++r) {
            x[r] += (sign == 0 ? c : -c) * L[r * 4 + i];
          }
          if (!transition.Predict(x.data(), Y.col(1 + i + 4 * sign).data(),
                                  nullptr, nullptr, nullptr)) {
            return internal::ObstacleTransitionFailed(k, error);
          }
        }
      }
      ObstacleState m = Y.col(0);
      for (int p = 1; p < 9; ++p) m += wm[p] * (Y.col(p) - Y.col(0));
      StateMatrix P = StateMatrix::Zero();
      for (int p = 0; p < 9; ++p) {
        const ObstacleState d = Y.col(p) - m;
        P += wc[p] * d * d.transpose();
      }
      for (int i = 0; i < 4; ++i) P(i, i) += var[i];
      if (!internal::FinishObstacleStage(k, m, P, out, error)) return false;
    }
    return true;
  }

 private:
  UnscentedTransform ut4_;
  UnscentedTransform ut8_;
};

}  // namespace

std::unique_ptr<Propagator> NewUnscentedPropagator(
    const PropagatorOptions& options) {
  return std::make_unique<UnscentedPropagator>(options);
}

}  // namespace riskmpc
