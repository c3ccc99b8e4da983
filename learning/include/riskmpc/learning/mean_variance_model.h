// A StochasticModel seen as a DifferentiableModel with outputs
// [mean (p), variance (p)], so that templated (Jet) code can call a GP
// through ModelToFunctor: the GP evaluates in double with its analytic
// Jacobians and the chain rule is applied to the Jets.
//
//   riskmpc::GpResidualModel g;  ... g.Fit(data, true, nullptr);
//   riskmpc::MeanVarianceModel mv(&g);
//   riskmpc::ModelToFunctor<8, 6> functor(mv);
//   ceres::Jet<double, 6> xu[6], out[8];  // out = [mean (4), variance (4)]
//   functor(xu, out);
#ifndef RISKMPC_LEARNING_MEAN_VARIANCE_MODEL_H_
#define RISKMPC_LEARNING_MEAN_VARIANCE_MODEL_H_

#include "riskmpc/core/differentiable_model.h"
#include "riskmpc/core/stochastic_model.h"

namespace riskmpc {

class MeanVarianceModel final : public DifferentiableModel {
 public:
  // model must outlive this adapter and have at most 16 outputs and inputs.
  explicit MeanVarianceModel(const StochasticModel* model);
  int NumInputs() const override { return model_->NumInputs(); }
  int NumOutputs() const override { return 2 * model_->NumOutputs(); }
  bool Evaluate(const double* x, double* y, double* jacobian) const override;

 private:
  const StochasticModel* model_;
};

}  // namespace riskmpc

#endif  // RISKMPC_LEARNING_MEAN_VARIANCE_MODEL_H_
