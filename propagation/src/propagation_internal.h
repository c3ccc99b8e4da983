// Internal building blocks shared by the built-in propagators: the repaired
// Cholesky factor in double and Jet arithmetic, bridges from the run-time
// models to templated stage maps, the moment-carrying horizon driver that
// chains small stage Jacobians, and input validation.
#ifndef RISKMPC_PROPAGATION_SRC_PROPAGATION_INTERNAL_H_
#define RISKMPC_PROPAGATION_SRC_PROPAGATION_INTERNAL_H_

#include <ceres/jet.h>

#include <Eigen/Core>
#if defined(__FMA__)
#include <immintrin.h>
#endif
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <type_traits>

#include "riskmpc/core/differentiable_model.h"
#include "riskmpc/core/stochastic_model.h"
#include "riskmpc/core/types.h"
#include "riskmpc/propagation/propagator.h"
#include "riskmpc/propagation/unscented_transform.h"

namespace riskmpc {
namespace internal {

// Moment state s = [mu (4), vech(Sigma) (10)] and stage input [s, u].
inline constexpr int kVechDim = 10;
inline constexpr int kMomentDim = kStateDim + kVechDim;      // 14
inline constexpr int kStageInputs = kMomentDim + kInputDim;  // 16
using Jet16 = ceres::Jet<double, kStageInputs>;

// Column-major lower-triangle ordering of vech for a 4 x 4 matrix.
inline constexpr int kVechRow[kVechDim] = {0, 1, 2, 3, 1, 2, 3, 2, 3, 3};
inline constexpr int kVechCol[kVechDim] = {0, 0, 0, 0, 1, 1, 1, 2, 2, 3};

inline double Value(double x) { return x; }
template <int N>
double Value(const ceres::Jet<double, N>& x) {
  return x.a;
}
// True when x is zero and does not vary (a zero Jet has a zero derivative).
inline bool IsFixedZero(double x) { return x == 0.0; }
template <int N>
bool IsFixedZero(const ceres::Jet<double, N>& x) {
  return x.a == 0.0 && x.v.isZero(0.0);
}

// y[r] = val[r] with, for Jets, derivative sum_c jac(r, c) dx[c] (jac is
// nout x nin row-major; ignored in double).
inline void Chain(const double*, int, const double* val, const double*,
                  int nout, double* y) {
  for (int r = 0; r < nout; ++r) y[r] = val[r];
}
template <int N>
void Chain(const ceres::Jet<double, N>* x, int nin, const double* val,
           const double* jac, int nout, ceres::Jet<double, N>* y) {
  for (int r = 0; r < nout; ++r) {
    y[r].a = val[r];
    y[r].v.setZero();
    for (int c = 0; c < nin; ++c) {
      const double d = jac[r * nin + c];
      if (d != 0.0) y[r].v += d * x[c].v;
    }
  }
}

// Lower Cholesky factor of the symmetric n x n S (row-major, lower triangle
// read) into L (row-major, upper triangle zeroed), with the repair of
// LowerSquareRoot: a pivot at or below tol * max diag is a zero column with
// zero derivative. Works for double and Jets, so the factor's sensitivity
// stays finite and is exactly zero for a fixed zero covariance. Returns the
// number of repaired columns.
template <typename T>
int RepairedCholesky(int n, const T* S, T* L) {
  using std::sqrt;
  double scale = 0.0;
  for (int i = 0; i < n; ++i) {
    scale = std::max(scale, std::abs(Value(S[i * n + i])));
  }
  const double tol = kSquareRootPivotTolerance * scale;
  int repaired = 0;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < j; ++i) L[i * n + j] = T(0.0);
    T d = S[j * n + j];
    for (int k = 0; k < j; ++k) d -= L[j * n + k] * L[j * n + k];
    if (!(Value(d) > tol)) {
      ++repaired;
      for (int i = j; i < n; ++i) L[i * n + j] = T(0.0);
      continue;
    }
    const T ljj = sqrt(d);
    L[j * n + j] = ljj;
    for (int i = j + 1; i < n; ++i) {
      T s = S[i * n + j];
      for (int k = 0; k < j; ++k) s -= L[i * n + k] * L[j * n + k];
      L[i * n + j] = s / ljj;
    }
  }
  return repaired;
}

// Unpacks vech into a full symmetric row-major 4 x 4.
template <typename T>
void VechToFull(const T* vech, T* S) {
  for (int q = 0; q < kVechDim; ++q) {
    S[kVechRow[q] * 4 + kVechCol[q]] = vech[q];
    S[kVechCol[q] * 4 + kVechRow[q]] = vech[q];
  }
}

// The ego's learned mean dynamics F = f + mu^g and the residual variance.
struct EgoModels {
  const DifferentiableModel* nominal = nullptr;
  const StochasticModel* residual = nullptr;  // may be null
};

// F(xu) (4), its 4 x 6 Jacobian and the residual variance (4) with its
// 4 x 6 Jacobian; any output may be null. Fails when a model fails or the
// variance is negative or not finite.
bool EvalEgo(const EgoModels& m, const double* xu, double* y, double* jac,
             double* var, double* var_jac);

// F at Jet or double inputs, optionally with the residual variance; model
// Jacobians are analytic (chain rule on the Jets).
template <typename T>
bool EgoMean(const EgoModels& m, const T* xu, T* y, T* var) {
  constexpr bool kJet = !std::is_same<T, double>::value;
  double xd[6], yd[4], jac[24], vd[4], vjac[24];
  for (int i = 0; i < 6; ++i) xd[i] = Value(xu[i]);
  if (!EvalEgo(m, xd, yd, kJet ? jac : nullptr, var ? vd : nullptr,
               (var && kJet) ? vjac : nullptr)) {
    return false;
  }
  Chain(xu, 6, yd, jac, 4, y);
  if (var) Chain(xu, 6, vd, vjac, 4, var);
  return true;
}

// The residual variance alone (zero without a residual).
template <typename T>
bool EgoVariance(const EgoModels& m, const T* xu, T* var) {
  constexpr bool kJet = !std::is_same<T, double>::value;
  double xd[6], vd[4], vjac[24];
  if (m.residual == nullptr) {
    for (int i = 0; i < 4; ++i) var[i] = T(0.0);
    return true;
  }
  for (int i = 0; i < 6; ++i) xd[i] = Value(xu[i]);
  if (!m.residual->Predict(xd, nullptr, vd, nullptr, kJet ? vjac : nullptr)) {
    return false;
  }
  for (int i = 0; i < 4; ++i) {
    if (!(vd[i] >= 0.0) || !std::isfinite(vd[i])) return false;
  }
  Chain(xu, 6, vd, vjac, 4, var);
  return true;
}

// Value and Jacobian of a model given by eval(x, y, jac) (analytic Jacobian
// in double), at Jet or double x. For Jets the Jacobian's own derivative
// (the model's second derivative) comes from central differences of the
// analytic Jacobian, only along inputs that vary. nin <= 8, nout <= 4.
template <typename Eval>
bool ValueAndJacobian(const Eval& eval, int nin, int nout, const double* x,
                      double* y, double* jac) {
  return eval(x, y, jac);
}
template <typename Eval, int N>
bool ValueAndJacobian(const Eval& eval, int nin, int nout,
                      const ceres::Jet<double, N>* x, ceres::Jet<double, N>* y,
                      ceres::Jet<double, N>* jac) {
  double xd[8], yd[4], jd[32], jp[32], jm[32], yt[4];
  for (int i = 0; i < nin; ++i) xd[i] = x[i].a;
  if (!eval(xd, yd, jd)) return false;
  Chain(x, nin, yd, jd, nout, y);
  for (int e = 0; e < nout * nin; ++e) {
    jac[e].a = jd[e];
    jac[e].v.setZero();
  }
  for (int c = 0; c < nin; ++c) {
    if (x[c].v.isZero(0.0)) continue;
    // Step near the cube root of machine epsilon, scaled to the input.
    const double h = 6e-6 * std::max(1.0, std::abs(xd[c]));
    const double saved = xd[c];
    xd[c] = saved + h;
    if (!eval(xd, yt, jp)) return false;
    xd[c] = saved - h;
    if (!eval(xd, yt, jm)) return false;
    xd[c] = saved;
    for (int e = 0; e < nout * nin; ++e) {
      const double d = (jp[e] - jm[e]) / (2.0 * h);
      if (d != 0.0) jac[e].v += d * x[c].v;
    }
  }
  return true;
}

// Checks the problem and the controls; the message names the field.
bool ValidateProblem(const PropagationProblem& problem,
                     const Eigen::MatrixX2d& controls, std::string* error);
// Checks a forecast's inputs and sizes out for K stages with stage 0 the
// certain start (mean xi0, zero covariance): the common start of every
// ForecastObstacle. Returns false (out untouched) on bad input.
bool StartObstacleForecast(const StochasticModel& transition,
                           const ObstacleState& xi0, int horizon,
                           ObstacleForecast* out, std::string* error);
// The end of forecast stage k: false with a message when the mean or the
// covariance is not finite, else stored as stage k + 1, the covariance
// symmetrised against round-off.
bool FinishObstacleStage(int k, const ObstacleState& mean, const StateMatrix& P,
                         ObstacleForecast* out, std::string* error);
// False, with the message that the transition failed at stage k.
bool ObstacleTransitionFailed(int k, std::string* error);

// Sizes out for K stages, the obstacles and n_samples loss samples;
// allocates only when a size changes.
void ResizeOutput(int horizon, int num_obstacles, int num_samples,
                  bool with_sensitivities, bool with_covariance,
                  Propagation* out);

// Unscented options from the propagator options.
UnscentedTransform::Options UnscentedOptionsFrom(
    const PropagatorOptions& options);

// Per-obstacle, per-stage data a loss map needs.
struct ObstacleStage {
  const double* mean = nullptr;  // 4
  double factor[16];             // lower factor of the covariance, row-major
};

// Drives a moment propagator over the horizon. Stage must provide
//   template <typename T> bool operator()(const T* s, const T* u, T* next)
// over the moment state s (14) and input u (2), and Loss
//   int num_samples() const; const Eigen::VectorXd& mean_weights() const;
//   const Eigen::VectorXd& cov_weights() const;
//   template <typename T> bool operator()(const T* s, const ObstacleStage&,
//                                         T* values) const;
// Sensitivities chain the 14 x 16 stage Jacobians from one Jet16 pass per
// stage: dS_{k+1}/dU = G_s dS_k/dU + G_u E_k, using that dS_k/dU is zero
// beyond column 2k.
template <typename Stage, typename Loss>
bool PropagateMoments(const Stage& stage, const Loss& loss,
                      const PropagationProblem& problem,
                      const Eigen::MatrixX2d& controls, bool with_sensitivities,
                      Propagation* out, std::string* error);

// dst[c] = sum_q g[q] rows[q][c] for c < used, the terms in the order of q
// (zero g[q] skipped) as multiply-adds from zero, fused where the target
// has FMA. Four vectors of columns stay in registers over all q; written
// as dst[c] += ... per q, every term was a load, a multiply-add and a
// store, and the stores were the hot spot of the horizon's chain rule.
// The fusion is explicit because GCC's tuning for Zen leaves register
// accumulation chains unfused, and the sensitivities must not depend on
// where their sums live.
inline void ChainRows(const double* g, const double* const* rows, int num_rows,
                      int used, double* dst) {
  typedef double V4 __attribute__((vector_size(32)));
  typedef double U4 __attribute__((vector_size(32), aligned(8), may_alias));
  // By pointer: a vector returned by value changes the ABI without AVX.
  // b: four doubles at any double's address (U4); a V4 reference would
  // promise 32-byte alignment.
  auto fma4 = [](double a, const double* b, V4* acc) {
    const V4 bv = *reinterpret_cast<const U4*>(b);
#if defined(__FMA__)
    *acc = (V4)_mm256_fmadd_pd(_mm256_set1_pd(a), (__m256d)bv, (__m256d)*acc);
#else
    *acc += a * bv;
#endif
  };

  int c = 0;
  for (; c + 16 <= used; c += 16) {
    V4 a0 = {}, a1 = {}, a2 = {}, a3 = {};
    for (int q = 0; q < num_rows; ++q) {
      const double gq = g[q];
      if (gq == 0.0) continue;
      const double* src = rows[q] + c;
      fma4(gq, src, &a0);
      fma4(gq, src + 4, &a1);
      fma4(gq, src + 8, &a2);
      fma4(gq, src + 12, &a3);
    }
    *reinterpret_cast<U4*>(dst + c) = a0;
    *reinterpret_cast<U4*>(dst + c + 4) = a1;
    *reinterpret_cast<U4*>(dst + c + 8) = a2;
    *reinterpret_cast<U4*>(dst + c + 12) = a3;
  }
  for (; c + 4 <= used; c += 4) {
    V4 a0 = {};
    for (int q = 0; q < num_rows; ++q) {
      const double gq = g[q];
      if (gq == 0.0) continue;
      fma4(gq, rows[q] + c, &a0);
    }
    *reinterpret_cast<U4*>(dst + c) = a0;
  }
  for (; c < used; ++c) {
    double a = 0.0;
    for (int q = 0; q < num_rows; ++q) {
      const double gq = g[q];
      if (gq == 0.0) continue;
#if defined(__FMA__)
      a = std::fma(gq, rows[q][c], a);
#else
      a += gq * rows[q][c];
#endif
    }
    dst[c] = a;
  }
}

// Row r of dS_k/dU (S the moment state) inside a stage's Jacobians.
inline const double* MomentRow(const StagePrediction& st, int r) {
  if (r < kStateDim) return st.mean_jacobian.row(r).data();
  const int q = r - kStateDim;
  return st.covariance_jacobian.row(kVechCol[q] * 4 + kVechRow[q]).data();
}

template <typename Stage, typename Loss>
bool PropagateMoments(const Stage& stage, const Loss& loss,
                      const PropagationProblem& problem,
                      const Eigen::MatrixX2d& controls, bool with_sensitivities,
                      Propagation* out, std::string* error) {
  if (!ValidateProblem(problem, controls, error)) return false;
  const int K = problem.horizon;
  const int num_obs = static_cast<int>(problem.obstacles.size());
  const int nu = 2 * K;
  ResizeOutput(K, num_obs, loss.num_samples(), with_sensitivities, true, out);

  double s[kMomentDim] = {0.0};
  for (int i = 0; i < 4; ++i) s[i] = problem.x0[i];
  out->stages[0].mean = problem.x0;
  out->stages[0].covariance.setZero();

  double next[kMomentDim];
  Jet16 sj[kMomentDim], uj[kInputDim], nj[kMomentDim];
  for (int k = 0; k < K; ++k) {
    const double u[2] = {controls(k, 0), controls(k, 1)};
    if (!with_sensitivities) {
      if (!stage(s, u, next)) {
        if (error)
          *error = "model evaluation failed at stage " + std::to_string(k);
        return false;
      }
    } else {
      for (int i = 0; i < kMomentDim; ++i) sj[i] = Jet16(s[i], i);
      for (int i = 0; i < kInputDim; ++i) uj[i] = Jet16(u[i], kMomentDim + i);
      if (!stage(sj, uj, nj)) {
        if (error)
          *error = "model evaluation failed at stage " + std::to_string(k);
        return false;
      }
      for (int i = 0; i < kMomentDim; ++i) next[i] = nj[i].a;
    }
    for (int i = 0; i < kMomentDim; ++i) {
      if (!std::isfinite(next[i])) {
        if (error)
          *error = "non-finite prediction at stage " + std::to_string(k + 1);
        return false;
      }
    }
    StagePrediction& to = out->stages[k + 1];
    for (int i = 0; i < 4; ++i) to.mean[i] = next[i];
    double S[16];
    VechToFull(next + kStateDim, S);
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) to.covariance(r, c) = S[r * 4 + c];
    }
    if (with_sensitivities) {
      const StagePrediction& from = out->stages[k];
      const double* rows[kMomentDim];
      for (int q = 0; q < kMomentDim; ++q) rows[q] = MomentRow(from, q);
      const int used = 2 * k;  // columns of dS_k/dU that can be nonzero
      for (int r = 0; r < kMomentDim; ++r) {
        double* dst = r < kStateDim ? to.mean_jacobian.row(r).data()
                                    : to.covariance_jacobian
                                          .row(kVechCol[r - kStateDim] * 4 +
                                               kVechRow[r - kStateDim])
                                          .data();
        const auto& g = nj[r].v;
        ChainRows(g.data(), rows, kMomentDim, used, dst);
        for (int c = used + 2; c < nu; ++c) dst[c] = 0.0;
        dst[used] = g[kMomentDim];
        dst[used + 1] = g[kMomentDim + 1];
      }
      // Upper-triangle rows of d vec(Sigma) mirror the lower ones.
      for (int q = 0; q < kVechDim; ++q) {
        if (kVechRow[q] == kVechCol[q]) continue;
        to.covariance_jacobian.row(kVechRow[q] * 4 + kVechCol[q]) =
            to.covariance_jacobian.row(kVechCol[q] * 4 + kVechRow[q]);
      }
    }
    for (int i = 0; i < kMomentDim; ++i) s[i] = next[i];
  }

  // Loss sample sets, stage by stage, from the stored moments.
  if (num_obs == 0) return true;
  const int ns = loss.num_samples();
  Jet16 vj[17];
  for (int k = 0; k <= K; ++k) {
    StagePrediction& st = out->stages[k];
    double sk[kMomentDim];
    for (int i = 0; i < 4; ++i) sk[i] = st.mean[i];
    for (int q = 0; q < kVechDim; ++q) {
      sk[kStateDim + q] = st.covariance(kVechRow[q], kVechCol[q]);
    }
    for (int j = 0; j < num_obs; ++j) {
      const ObstacleForecast& fc = problem.obstacles[j];
      ObstacleStage ob;
      ob.mean = fc.means[k].data();
      double cov[16];
      for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 4; ++c) cov[r * 4 + c] = fc.covariances[k](r, c);
      }
      RepairedCholesky(4, cov, ob.factor);
      LossSamples& ls = st.losses[j];
      ls.mean_weights = loss.mean_weights();
      ls.cov_weights = loss.cov_weights();
      ls.center = 0;
      if (!with_sensitivities) {
        if (!loss(sk, ob, ls.values.data())) {
          if (error)
            *error = "loss evaluation failed at stage " + std::to_string(k);
          return false;
        }
      } else {
        for (int i = 0; i < kMomentDim; ++i) sj[i] = Jet16(sk[i], i);
        if (!loss(sj, ob, vj)) {
          if (error)
            *error = "loss evaluation failed at stage " + std::to_string(k);
          return false;
        }
        const double* rows[kMomentDim];
        for (int q = 0; q < kMomentDim; ++q) rows[q] = MomentRow(st, q);
        RowMatrix& lj = st.loss_jacobians[j];
        const int used = 2 * k;
        for (int i = 0; i < ns; ++i) {
          ls.values[i] = vj[i].a;
          double* dst = lj.row(i).data();
          ChainRows(vj[i].v.data(), rows, kMomentDim, used, dst);
          for (int c = used; c < nu; ++c) dst[c] = 0.0;
        }
      }
      if (!ls.values.allFinite()) {
        if (error)
          *error = "non-finite loss at stage " + std::to_string(k) +
                   ", obstacle " + std::to_string(j);
        return false;
      }
    }
  }
  return true;
}

}  // namespace internal

// Factories of the built-ins, registered in propagator.cc.
std::unique_ptr<Propagator> NewUnscentedPropagator(
    const PropagatorOptions& options);
std::unique_ptr<Propagator> NewLinearizationPropagator(
    const PropagatorOptions& options);
std::unique_ptr<Propagator> NewMonteCarloPropagator(
    const PropagatorOptions& options);

}  // namespace riskmpc

#endif  // RISKMPC_PROPAGATION_SRC_PROPAGATION_INTERNAL_H_
