// Test doubles for the propagation tests and benchmark: linear models with
// closed-form propagation, an RBF-sum residual with the cost profile of an
// exact GP (M centres, posterior-variance quadratic form), and obstacle
// transitions.
#ifndef RISKMPC_TESTS_PROPAGATION_TEST_MODELS_H_
#define RISKMPC_TESTS_PROPAGATION_TEST_MODELS_H_

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <random>
#include <vector>

#include "riskmpc/core/differentiable_model.h"
#include "riskmpc/core/stochastic_model.h"
#include "riskmpc/core/types.h"

namespace riskmpc {
namespace testing_models {

using Mat46 = Eigen::Matrix<double, 4, 6, Eigen::RowMajor>;

// f(x, u) = A x + B u, as one 4 x 6 matrix [A B].
class LinearDynamics final : public DifferentiableModel {
 public:
  explicit LinearDynamics(const Mat46& ab) : ab_(ab) {}
  int NumInputs() const override { return 6; }
  int NumOutputs() const override { return 4; }
  bool Evaluate(const double* xu, double* y, double* jac) const override {
    Eigen::Map<Eigen::Matrix<double, 4, 1>>{y} =
        ab_ * Eigen::Map<const Eigen::Matrix<double, 6, 1>>(xu);
    if (jac) Eigen::Map<Mat46>{jac} = ab_;
    return true;
  }

 private:
  Mat46 ab_;
};

// Residual with mean G [x; u] + c and variance q (1 + s x_0^2): with s = 0
// the whole model is linear-Gaussian; s > 0 makes the variance depend on
// the point where it is taken.
class LinearResidual final : public StochasticModel {
 public:
  LinearResidual(const Mat46& g, const Eigen::Vector4d& c,
                 const Eigen::Vector4d& q, double s = 0.0)
      : g_(g), c_(c), q_(q), s_(s) {}
  int NumInputs() const override { return 6; }
  int NumOutputs() const override { return 4; }
  bool Predict(const double* xu, double* mean, double* var, double* mj,
               double* vj) const override {
    Eigen::Map<const Eigen::Matrix<double, 6, 1>> x(xu);
    if (mean) Eigen::Map<Eigen::Vector4d>{mean} = g_ * x + c_;
    if (mj) Eigen::Map<Mat46>{mj} = g_;
    if (var) {
      for (int i = 0; i < 4; ++i) var[i] = q_[i] * (1.0 + s_ * x[0] * x[0]);
    }
    if (vj) {
      Eigen::Map<Mat46> V(vj);
      V.setZero();
      for (int i = 0; i < 4; ++i) V(i, 0) = q_[i] * 2.0 * s_ * x[0];
    }
    return true;
  }

 private:
  Mat46 g_;
  Eigen::Vector4d c_, q_;
  double s_;
};

// mean_o(x) = sum_j a_oj k_o(x, c_j), var_o(x) = sf2_o + noise_o -
// k_o^T B_o k_o with B_o = (K_o + noise_o I)^{-1}: the posterior of an exact
// GP per output with its own lengthscales, trained on random targets at the
// centres. Analytic Jacobians.
class RbfSumResidual final : public StochasticModel {
 public:
  // Centres uniform in [lo, hi] per input; lengthscales ls (scaled per
  // output), targets ~ N(0, amplitude^2).
  RbfSumResidual(int num_centres, unsigned seed,
                 const Eigen::Matrix<double, 6, 1>& lo,
                 const Eigen::Matrix<double, 6, 1>& hi,
                 const Eigen::Matrix<double, 6, 1>& ls, double amplitude,
                 double noise_variance)
      : m_(num_centres), centres_(num_centres, 6) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unif(0.0, 1.0);
    std::normal_distribution<double> normal(0.0, 1.0);
    for (int j = 0; j < m_; ++j) {
      for (int d = 0; d < 6; ++d) {
        centres_(j, d) = lo[d] + (hi[d] - lo[d]) * unif(rng);
      }
    }
    for (int o = 0; o < 4; ++o) {
      Output& out = outputs_[o];
      out.inv_ls2 = (ls * (1.0 + 0.25 * o)).array().square().inverse();
      out.sf2 = amplitude * amplitude;
      out.noise = noise_variance;
      Eigen::MatrixXd K(m_, m_);
      for (int i = 0; i < m_; ++i) {
        for (int j = 0; j < m_; ++j) {
          K(i, j) = Kernel(out, centres_.row(i).transpose(),
                           centres_.row(j).transpose());
        }
      }
      K.diagonal().array() += out.noise;
      Eigen::VectorXd y(m_);
      for (int i = 0; i < m_; ++i) y[i] = amplitude * normal(rng);
      Eigen::LLT<Eigen::MatrixXd> llt(K);
      out.a = llt.solve(y);
      out.B = llt.solve(Eigen::MatrixXd::Identity(m_, m_));
    }
  }
  int NumInputs() const override { return 6; }
  int NumOutputs() const override { return 4; }

  bool Predict(const double* xu, double* mean, double* var, double* mj,
               double* vj) const override {
    Eigen::Map<const Eigen::Matrix<double, 6, 1>> x(xu);
    thread_local Eigen::VectorXd k, bk;
    thread_local Eigen::MatrixXd diff;
    k.resize(m_);
    diff.resize(m_, 6);
    for (int o = 0; o < 4; ++o) {
      const Output& out = outputs_[o];
      for (int j = 0; j < m_; ++j) {
        double e = 0.0;
        for (int d = 0; d < 6; ++d) {
          const double t = x[d] - centres_(j, d);
          diff(j, d) = t * out.inv_ls2[d];
          e += t * t * out.inv_ls2[d];
        }
        k[j] = out.sf2 * std::exp(-0.5 * e);
      }
      if (mean) mean[o] = out.a.dot(k);
      if (mj) {
        // d k_j / d x_d = -k_j (x_d - c_jd) / ls_d^2.
        for (int d = 0; d < 6; ++d) {
          double s = 0.0;
          for (int j = 0; j < m_; ++j) s -= out.a[j] * k[j] * diff(j, d);
          mj[o * 6 + d] = s;
        }
      }
      if (var || vj) {
        bk.noalias() = out.B * k;
        if (var) var[o] = out.sf2 + out.noise - k.dot(bk);
        if (vj) {
          for (int d = 0; d < 6; ++d) {
            double s = 0.0;
            for (int j = 0; j < m_; ++j) s += bk[j] * k[j] * diff(j, d);
            vj[o * 6 + d] = 2.0 * s;
          }
        }
      }
    }
    return true;
  }

 private:
  struct Output {
    Eigen::Matrix<double, 6, 1> inv_ls2;
    double sf2 = 1.0, noise = 1e-4;
    Eigen::VectorXd a;
    Eigen::MatrixXd B;
  };
  static double Kernel(const Output& out, const Eigen::Matrix<double, 6, 1>& a,
                       const Eigen::Matrix<double, 6, 1>& b) {
    return out.sf2 *
           std::exp(-0.5 *
                    ((a - b).array().square() * out.inv_ls2.array()).sum());
  }
  int m_;
  Eigen::MatrixXd centres_;
  Output outputs_[4];
};

// The residual the benchmark and the accuracy table use: M centres around a
// straight drive at about 5 m/s from the origin.
inline RbfSumResidual MakeBicycleResidual(int num_centres = 50,
                                          unsigned seed = 7) {
  Eigen::Matrix<double, 6, 1> lo, hi, ls;
  lo << -2.0, -3.0, -0.4, 3.0, -1.0, -0.3;
  hi << 20.0, 3.0, 0.4, 7.0, 1.0, 0.3;
  ls << 6.0, 2.0, 0.5, 2.0, 1.0, 0.3;
  return RbfSumResidual(num_centres, seed, lo, hi, ls, 0.05, 1e-4);
}

// Obstacle transition xi+ = F xi + b with variance q (1 + s xi_0^2).
class LinearTransition final : public StochasticModel {
 public:
  LinearTransition(const Eigen::Matrix4d& f, const Eigen::Vector4d& b,
                   const Eigen::Vector4d& q, double s = 0.0)
      : f_(f), b_(b), q_(q), s_(s) {}
  int NumInputs() const override { return 4; }
  int NumOutputs() const override { return 4; }
  bool Predict(const double* xi, double* mean, double* var, double* mj,
               double* vj) const override {
    Eigen::Map<const Eigen::Vector4d> x(xi);
    if (mean) Eigen::Map<Eigen::Vector4d>{mean} = f_ * x + b_;
    if (mj) {
      Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>{mj} = f_;
    }
    if (var) {
      for (int i = 0; i < 4; ++i) var[i] = q_[i] * (1.0 + s_ * x[0] * x[0]);
    }
    if (vj) {
      Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>> V(vj);
      V.setZero();
      for (int i = 0; i < 4; ++i) V(i, 0) = q_[i] * 2.0 * s_ * x[0];
    }
    return true;
  }

 private:
  Eigen::Matrix4d f_;
  Eigen::Vector4d b_, q_;
  double s_;
};

// Constant-velocity obstacle [x, y, phi, v] with a small heading drift and
// speed-dependent noise: nonlinear, cheap.
class ConstantVelocityTransition final : public StochasticModel {
 public:
  explicit ConstantVelocityTransition(double ts = 0.1) : ts_(ts) {}
  int NumInputs() const override { return 4; }
  int NumOutputs() const override { return 4; }
  bool Predict(const double* xi, double* mean, double* var, double* mj,
               double* vj) const override {
    const double c = std::cos(xi[2]), s = std::sin(xi[2]), v = xi[3];
    if (mean) {
      mean[0] = xi[0] + ts_ * v * c;
      mean[1] = xi[1] + ts_ * v * s;
      mean[2] = xi[2];
      mean[3] = xi[3];
    }
    if (mj) {
      Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>> J(mj);
      J.setIdentity();
      J(0, 2) = -ts_ * v * s;
      J(0, 3) = ts_ * c;
      J(1, 2) = ts_ * v * c;
      J(1, 3) = ts_ * s;
    }
    if (var) {
      var[0] = var[1] = 1e-3 * (1.0 + 0.1 * v * v);
      var[2] = 1e-4;
      var[3] = 1e-3;
    }
    if (vj) {
      Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>> V(vj);
      V.setZero();
      V(0, 3) = V(1, 3) = 1e-3 * 0.2 * v;
    }
    return true;
  }

 private:
  double ts_;
};

// l(z) = a^T z + b over z = [x, xi].
class LinearLoss final : public DifferentiableModel {
 public:
  LinearLoss(const Eigen::Matrix<double, 8, 1>& a, double b) : a_(a), b_(b) {}
  int NumInputs() const override { return 8; }
  int NumOutputs() const override { return 1; }
  bool Evaluate(const double* z, double* l, double* jac) const override {
    l[0] = a_.dot(Eigen::Map<const Eigen::Matrix<double, 8, 1>>(z)) + b_;
    if (jac) Eigen::Map<Eigen::Matrix<double, 8, 1>>{jac} = a_;
    return true;
  }

 private:
  Eigen::Matrix<double, 8, 1> a_;
  double b_;
};

// Polar to Cartesian (Julier and Uhlmann): moments of (r cos t, r sin t)
// for independent Gaussian r and t, by n-sample Monte Carlo.
struct PolarMoments {
  Eigen::Vector2d mean;
  Eigen::Matrix2d cov;
};

inline PolarMoments PolarMonteCarlo(const Eigen::Vector2d& mu,
                                    const Eigen::Matrix2d& cov, int n) {
  std::mt19937_64 rng(12345);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double sr = std::sqrt(cov(0, 0)), st = std::sqrt(cov(1, 1));
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  Eigen::Matrix2d sq = Eigen::Matrix2d::Zero();
  for (int i = 0; i < n; ++i) {
    const double r = mu[0] + sr * normal(rng);
    const double t = mu[1] + st * normal(rng);
    const Eigen::Vector2d y(r * std::cos(t), r * std::sin(t));
    sum += y;
    sq += y * y.transpose();
  }
  PolarMoments m;
  m.mean = sum / n;
  m.cov = (sq - n * m.mean * m.mean.transpose()) / (n - 1);
  return m;
}

}  // namespace testing_models
}  // namespace riskmpc

#endif  // RISKMPC_TESTS_PROPAGATION_TEST_MODELS_H_
