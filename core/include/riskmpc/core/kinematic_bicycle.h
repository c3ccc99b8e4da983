// The nominal ego model: the paper's kinematic bicycle (Sec. V-A),
//
//   x+   = x + Ts v cos(phi + beta)
//   y+   = y + Ts v sin(phi + beta)
//   phi+ = phi + Ts v tan(delta) cos(beta) / L
//   v+   = v + Ts a,              beta = atan(tan(delta) / 2),
//
// with Ts = 0.1 s and L = 4.611 m. KinematicBicycle is a templated functor
// (double or ceres::Jet); KinematicBicycleModel is the same map as a
// DifferentiableModel over [x, y, phi, v, a, delta] with an analytic Jacobian.
//
//   riskmpc::KinematicBicycleModel f;
//   double xu[6] = {0, 0, 0, 5, 0, 0.1}, next[4], jac[4 * 6];
//   f.Evaluate(xu, next, jac);
#ifndef RISKMPC_CORE_KINEMATIC_BICYCLE_H_
#define RISKMPC_CORE_KINEMATIC_BICYCLE_H_

#include <cmath>
#include <string>

#include "riskmpc/core/differentiable_model.h"
#include "riskmpc/core/types.h"

namespace riskmpc {

struct KinematicBicycleParams {
  double ts = 0.1;        // sampling time [s]
  double length = 4.611;  // car length L [m] (paper Sec. V-A)
  bool IsValid(std::string* error) const;
};

struct KinematicBicycle {
  KinematicBicycleParams params;

  template <typename T>
  bool operator()(const T* x, const T* u, T* next) const {
    using std::atan;
    using std::cos;
    using std::sin;
    using std::tan;
    const T tan_delta = tan(u[kSteer]);
    const T beta = atan(T(0.5) * tan_delta);
    Advance(x, u, tan_delta, cos(x[kPhi] + beta), sin(x[kPhi] + beta),
            cos(beta), next);
    return true;
  }

  // The step from its trigonometric values: tan(delta), cos and sin of
  // phi + beta, cos(beta). KinematicBicycleModel's Jacobian needs the same
  // values and passes them in, so that each is computed once.
  template <typename T>
  void Advance(const T* x, const T* u, const T& tan_delta, const T& cos_course,
               const T& sin_course, const T& cos_beta, T* next) const {
    const T v = x[kV];
    next[kX] = x[kX] + T(params.ts) * v * cos_course;
    next[kY] = x[kY] + T(params.ts) * v * sin_course;
    next[kPhi] =
        x[kPhi] + T(params.ts) * v * tan_delta * cos_beta / T(params.length);
    next[kV] = v + T(params.ts) * u[kAccel];
  }

  // Single-argument form over the stacked [x, u], for AutoDiffModel.
  template <typename T>
  bool operator()(const T* xu, T* next) const {
    return (*this)(xu, xu + kStateDim, next);
  }
};

class KinematicBicycleModel final : public DifferentiableModel {
 public:
  explicit KinematicBicycleModel(
      KinematicBicycleParams params = KinematicBicycleParams())
      : model_{params} {}
  int NumInputs() const override { return kStateDim + kInputDim; }
  int NumOutputs() const override { return kStateDim; }
  // Analytic Jacobian (4 x 6, row-major).
  bool Evaluate(const double* xu, double* next,
                double* jacobian) const override;
  const KinematicBicycleParams& params() const { return model_.params; }
  const KinematicBicycle& functor() const { return model_; }

 private:
  KinematicBicycle model_;
};

// Radius of the steady circle driven at steering angle delta:
// L / (tan(delta) cos(beta)).
double KinematicTurnRadius(double delta, double length);

}  // namespace riskmpc

#endif  // RISKMPC_CORE_KINEMATIC_BICYCLE_H_
