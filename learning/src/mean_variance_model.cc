#include "riskmpc/learning/mean_variance_model.h"

#include <cassert>

namespace riskmpc {

MeanVarianceModel::MeanVarianceModel(const StochasticModel* model)
    : model_(model) {
  assert(model != nullptr);
  assert(model->NumInputs() <= 16 && model->NumOutputs() <= 16);
}

bool MeanVarianceModel::Evaluate(const double* x, double* y,
                                 double* jacobian) const {
  const int p = model_->NumOutputs(), n = model_->NumInputs();
  // Row-major [mean rows; variance rows]: the two Jacobians are contiguous.
  return model_->Predict(x, y, y + p, jacobian,
                         jacobian != nullptr ? jacobian + p * n : nullptr);
}

}  // namespace riskmpc
