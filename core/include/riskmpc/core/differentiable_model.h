// A vector function y = h(x) that returns its value and, on request, its
// Jacobian in double: the boundary between run-time plugins and autodiff.
//
// Any templated functor `bool operator()(const T* x, T* y) const` becomes a
// DifferentiableModel through AutoDiffModel (the way
// ceres::AutoDiffCostFunction wraps a functor), and any DifferentiableModel can
// be called from Jet code through ModelToFunctor (the way
// ceres::CostFunctionToFunctor does): evaluate in double, then apply the chain
// rule to the Jets.
//
//   struct Square {
//     template <typename T> bool operator()(const T* x, T* y) const {
//       y[0] = x[0] * x[0];
//       return true;
//     }
//   };
//   riskmpc::AutoDiffModel<Square, 1, 1> model;
//   double x = 3.0, y, dy_dx;
//   model.Evaluate(&x, &y, &dy_dx);  // y = 9, dy_dx = 6
#ifndef RISKMPC_CORE_DIFFERENTIABLE_MODEL_H_
#define RISKMPC_CORE_DIFFERENTIABLE_MODEL_H_

#include <ceres/jet.h>

#include <Eigen/Core>
#include <type_traits>
#include <utility>

namespace riskmpc {

class DifferentiableModel {
 public:
  virtual ~DifferentiableModel() = default;
  virtual int NumInputs() const = 0;
  virtual int NumOutputs() const = 0;
  // y has NumOutputs() entries. jacobian, when not null, receives the
  // NumOutputs() x NumInputs() Jacobian in row-major order. Returns false when
  // the value cannot be computed (the outputs are then unspecified).
  virtual bool Evaluate(const double* x, double* y, double* jacobian) const = 0;
};

// Adapter from a templated functor with fixed sizes to DifferentiableModel.
// Jets are kNumInputs wide: keep models small and local.
template <typename Functor, int kNumOutputs, int kNumInputs>
class AutoDiffModel final : public DifferentiableModel {
 public:
  template <typename... Args>
  explicit AutoDiffModel(Args&&... args)
      : functor_(std::forward<Args>(args)...) {}

  int NumInputs() const override { return kNumInputs; }
  int NumOutputs() const override { return kNumOutputs; }
  const Functor& functor() const { return functor_; }

  bool Evaluate(const double* x, double* y, double* jacobian) const override {
    if (jacobian == nullptr) return functor_(x, y);
    using JetT = ceres::Jet<double, kNumInputs>;
    JetT xj[kNumInputs];
    JetT yj[kNumOutputs];
    for (int i = 0; i < kNumInputs; ++i) xj[i] = JetT(x[i], i);
    if (!functor_(xj, yj)) return false;
    for (int r = 0; r < kNumOutputs; ++r) {
      y[r] = yj[r].a;
      for (int c = 0; c < kNumInputs; ++c) {
        jacobian[r * kNumInputs + c] = yj[r].v[c];
      }
    }
    return true;
  }

 private:
  Functor functor_;
};

// Calls a DifferentiableModel from templated code with compile-time sizes.
template <int kNumOutputs, int kNumInputs>
class ModelToFunctor {
 public:
  explicit ModelToFunctor(const DifferentiableModel& model) : model_(model) {}

  bool operator()(const double* x, double* y) const {
    return model_.Evaluate(x, y, nullptr);
  }

  template <typename T, int N>
  bool operator()(const ceres::Jet<T, N>* x, ceres::Jet<T, N>* y) const {
    double xd[kNumInputs], yd[kNumOutputs], jac[kNumOutputs * kNumInputs];
    for (int i = 0; i < kNumInputs; ++i) xd[i] = x[i].a;
    if (!model_.Evaluate(xd, yd, jac)) return false;
    for (int r = 0; r < kNumOutputs; ++r) {
      y[r].a = yd[r];
      y[r].v.setZero();
      for (int c = 0; c < kNumInputs; ++c) {
        y[r].v += jac[r * kNumInputs + c] * x[c].v;
      }
    }
    return true;
  }

 private:
  const DifferentiableModel& model_;
};

}  // namespace riskmpc

#endif  // RISKMPC_CORE_DIFFERENTIABLE_MODEL_H_
