// "montecarlo": N independent particles x_{k+1} = F(x_k, u_k) + sqrt(Sigma^g)
// eps_k with common random numbers: eps depends only on (mc_seed, particle,
// stage, component) through a counter-based generator, so every call of one
// propagator sees the same noise and the objective is a smooth function of
// U. Each particle carries its own 4 x 2K sensitivity (never one dense
// matrix over all particles).
//
// Obstacles: ForecastObstacle runs particles through the transition and
// stores their sample moments; Propagate pairs ego particle p with an
// obstacle sample mean_k + L_k eta_{p,k} from that Gaussian (independent of
// the ego, as in the paper's block-diagonal joint covariance).
//
// Loss samples: index 0 is the loss at the means with weight 0 (the centre),
// then the N particles with weight 1/N each.
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "propagation_internal.h"
#include "riskmpc/propagation/propagator.h"

namespace riskmpc {
namespace {

uint64_t Mix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Standard normal number for one (seed, stream, particle, stage, component)
// by Box-Muller on two hashed uniforms.
double CommonNormal(unsigned seed, uint64_t stream, uint64_t particle,
                    uint64_t stage, uint64_t component) {
  uint64_t h = Mix(seed);
  h = Mix(h ^ stream);
  h = Mix(h ^ particle);
  h = Mix(h ^ stage);
  h = Mix(h ^ component);
  const uint64_t h2 = Mix(h ^ 0x5851F42D4C957F2Dull);
  // Uniforms in (0, 1) from the top 53 bits.
  const double u1 = ((h >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  const double u2 = ((h2 >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

constexpr uint64_t kEgoStream = 1;
constexpr uint64_t kForecastStream = 2;
constexpr uint64_t kObstacleStreamBase = 16;

class MonteCarloPropagator final : public Propagator {
 public:
  explicit MonteCarloPropagator(const PropagatorOptions& options)
      : particles_(options.mc_particles), seed_(options.mc_seed) {}

  std::string name() const override { return "montecarlo"; }

  bool Propagate(const PropagationProblem& problem,
                 const Eigen::MatrixX2d& controls, bool with_sensitivities,
                 Propagation* out, std::string* error) const override {
    if (!internal::ValidateProblem(problem, controls, error)) return false;
    const int K = problem.horizon;
    const int N = particles_;
    const int nu = 2 * K;
    const int num_obs = static_cast<int>(problem.obstacles.size());
    internal::ResizeOutput(K, num_obs, N + 1, with_sensitivities, true, out);
    const internal::EgoModels models{problem.nominal, problem.residual};

    // Particle states and sensitivities: per-thread scratch, grown only.
    thread_local std::vector<double> xs, dxs, tmp;
    xs.resize(static_cast<size_t>(N) * 4);
    if (with_sensitivities) {
      dxs.assign(static_cast<size_t>(N) * 4 * nu, 0.0);
      tmp.resize(4 * nu);
    }
    for (int p = 0; p < N; ++p) {
      for (int i = 0; i < 4; ++i) xs[p * 4 + i] = problem.x0[i];
    }
    if (!Statistics(problem, 0, with_sensitivities, xs, dxs, out, error)) {
      return false;
    }
    double xu[6], y[4], J[24], var[4], VJ[24];
    for (int k = 0; k < K; ++k) {
      xu[4] = controls(k, 0);
      xu[5] = controls(k, 1);
      const int used = 2 * k;
      for (int p = 0; p < N; ++p) {
        double* x = &xs[p * 4];
        for (int i = 0; i < 4; ++i) xu[i] = x[i];
        if (!internal::EvalEgo(models, xu, y, with_sensitivities ? J : nullptr,
                               var, with_sensitivities ? VJ : nullptr)) {
          if (error)
            *error = "model evaluation failed at stage " + std::to_string(k) +
                     ", particle " + std::to_string(p);
          return false;
        }
        double sd[4], eps[4];
        for (int i = 0; i < 4; ++i) {
          sd[i] = std::sqrt(var[i]);
          eps[i] = CommonNormal(seed_, kEgoStream, p, k, i);
          x[i] = y[i] + sd[i] * eps[i];
        }
        if (!with_sensitivities) continue;
        // d sd / d(x, u) = d var / (2 sd); a zero variance contributes
        // nothing (its noise term vanishes).
        double M[24];
        for (int r = 0; r < 4; ++r) {
          const double f = sd[r] > 0.0 ? eps[r] / (2.0 * sd[r]) : 0.0;
          for (int c = 0; c < 6; ++c)
            M[r * 6 + c] = J[r * 6 + c] + f * VJ[r * 6 + c];
        }
        double* D = &dxs[static_cast<size_t>(p) * 4 * nu];
        for (int r = 0; r < 4; ++r) {
          for (int c = 0; c < used; ++c) {
            tmp[r * nu + c] =
                M[r * 6 + 0] * D[0 * nu + c] + M[r * 6 + 1] * D[1 * nu + c] +
                M[r * 6 + 2] * D[2 * nu + c] + M[r * 6 + 3] * D[3 * nu + c];
          }
        }
        for (int r = 0; r < 4; ++r) {
          for (int c = 0; c < used; ++c) D[r * nu + c] = tmp[r * nu + c];
          D[r * nu + used] = M[r * 6 + 4];
          D[r * nu + used + 1] = M[r * 6 + 5];
        }
      }
      if (!Statistics(problem, k + 1, with_sensitivities, xs, dxs, out,
                      error)) {
        return false;
      }
    }
    return true;
  }

  bool ForecastObstacle(const StochasticModel& transition,
                        const ObstacleState& xi0, int horizon,
                        ObstacleForecast* out,
                        std::string* error) const override {
    if (!internal::StartObstacleForecast(transition, xi0, horizon, out,
                                         error)) {
      return false;
    }
    const int N = particles_;
    std::vector<ObstacleState> xs(N, xi0);
    for (int k = 0; k < horizon; ++k) {
      ObstacleState sum = ObstacleState::Zero();
      for (int p = 0; p < N; ++p) {
        double m[4], var[4];
        if (!transition.Predict(xs[p].data(), m, var, nullptr, nullptr)) {
          return internal::ObstacleTransitionFailed(k, error);
        }
        for (int i = 0; i < 4; ++i) {
          const double sd = var[i] > 0.0 ? std::sqrt(var[i]) : 0.0;
          xs[p][i] = m[i] + sd * CommonNormal(seed_, kForecastStream, p, k, i);
        }
        sum += xs[p];
      }
      const ObstacleState mean = sum / N;
      StateMatrix P = StateMatrix::Zero();
      for (int p = 0; p < N; ++p) {
        const ObstacleState d = xs[p] - mean;
        P += d * d.transpose();
      }
      P /= (N - 1);
      if (!internal::FinishObstacleStage(k, mean, P, out, error)) return false;
    }
    return true;
  }

 private:
  // Sample mean and (unbiased) covariance of the particles at stage k, their
  // sensitivities, and the loss samples against every obstacle.
  bool Statistics(const PropagationProblem& problem, int k,
                  bool with_sensitivities, const std::vector<double>& xs,
                  const std::vector<double>& dxs, Propagation* out,
                  std::string* error) const {
    const int N = particles_;
    const int nu = 2 * problem.horizon;
    const int used = 2 * k;
    StagePrediction& st = out->stages[k];
    // Mean relative to particle 0: exact when all particles coincide (no
    // learned noise), so a zero covariance stays exactly zero.
    const Eigen::Map<const EgoState> x0(&xs[0]);
    EgoState shift = EgoState::Zero();
    for (int p = 1; p < N; ++p) {
      shift += Eigen::Map<const EgoState>(&xs[p * 4]) - x0;
    }
    const EgoState mean = x0 + shift / N;
    StateMatrix P = StateMatrix::Zero();
    for (int p = 0; p < N; ++p) {
      const EgoState d = Eigen::Map<const EgoState>(&xs[p * 4]) - mean;
      P += d * d.transpose();
    }
    st.mean = mean;
    st.covariance = P / (N - 1);
    if (with_sensitivities) {
      st.mean_jacobian.setZero();
      st.covariance_jacobian.setZero();
      for (int p = 0; p < N; ++p) {
        const double* D = &dxs[static_cast<size_t>(p) * 4 * nu];
        const EgoState d = Eigen::Map<const EgoState>(&xs[p * 4]) - mean;
        for (int r = 0; r < 4; ++r) {
          double* mj = st.mean_jacobian.row(r).data();
          for (int c = 0; c < used; ++c) mj[c] += D[r * nu + c];
        }
        // d Sigma_ab = sum_p (dx_a d_b + d_a dx_b) / (N - 1); the terms in
        // d mean vanish because the deviations sum to zero.
        for (int a = 0; a < 4; ++a) {
          for (int b = 0; b < 4; ++b) {
            double* cj = st.covariance_jacobian.row(b * 4 + a).data();
            for (int c = 0; c < used; ++c) {
              cj[c] += D[a * nu + c] * d[b] + d[a] * D[b * nu + c];
            }
          }
        }
      }
      st.mean_jacobian /= N;
      st.covariance_jacobian /= (N - 1);
    }
    const int num_obs = static_cast<int>(problem.obstacles.size());
    const double w = 1.0 / N;
    double z[8], g[8];
    for (int j = 0; j < num_obs; ++j) {
      const ObstacleForecast& fc = problem.obstacles[j];
      double cov[16], L[16];
      for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 4; ++c) cov[r * 4 + c] = fc.covariances[k](r, c);
      }
      internal::RepairedCholesky(4, cov, L);
      LossSamples& ls = st.losses[j];
      ls.center = 0;
      ls.mean_weights.setConstant(w);
      ls.mean_weights[0] = 0.0;
      ls.cov_weights = ls.mean_weights;
      RowMatrix* lj = with_sensitivities ? &st.loss_jacobians[j] : nullptr;
      if (lj) lj->setZero();
      for (int p = -1; p < N; ++p) {
        // p = -1 is the centre: both means.
        for (int i = 0; i < 4; ++i) {
          z[i] = p < 0 ? mean[i] : xs[p * 4 + i];
          z[4 + i] = fc.means[k][i];
        }
        if (p >= 0) {
          double eta[4];
          for (int i = 0; i < 4; ++i) {
            eta[i] = CommonNormal(seed_, kObstacleStreamBase + j, p, k, i);
          }
          for (int r = 0; r < 4; ++r) {
            for (int c = 0; c <= r; ++c) z[4 + r] += L[r * 4 + c] * eta[c];
          }
        }
        double l;
        if (!problem.loss->Evaluate(z, &l, lj ? g : nullptr) ||
            !std::isfinite(l)) {
          if (error)
            *error = "loss evaluation failed at stage " + std::to_string(k) +
                     ", obstacle " + std::to_string(j);
          return false;
        }
        ls.values[p + 1] = l;
        if (!lj) continue;
        double* dst = lj->row(p + 1).data();
        for (int r = 0; r < 4; ++r) {
          if (g[r] == 0.0) continue;
          const double* src =
              p < 0 ? st.mean_jacobian.row(r).data()
                    : &dxs[static_cast<size_t>(p) * 4 * nu + r * nu];
          for (int c = 0; c < used; ++c) dst[c] += g[r] * src[c];
        }
      }
    }
    return true;
  }

  int particles_;
  unsigned seed_;
};

}  // namespace

std::unique_ptr<Propagator> NewMonteCarloPropagator(
    const PropagatorOptions& options) {
  return std::make_unique<MonteCarloPropagator>(options);
}

}  // namespace riskmpc
