// The safety loss of paper eq. (2): l(x, xi) = r^2 - ||C (x - xi)||^2, with C
// picking the positions, positive when the ego is inside the safety radius r
// of the obstacle. As a DifferentiableModel over z = [x (4), xi (4)].
//
//   riskmpc::SafetyLoss loss(5.0);
//   double z[8] = {0, 0, 0, 5, 3, 0, 0, 3}, l, dl[8];
//   loss.Evaluate(z, &l, dl);  // l = 25 - 9 = 16
#ifndef RISKMPC_CORE_SAFETY_LOSS_H_
#define RISKMPC_CORE_SAFETY_LOSS_H_

#include "riskmpc/core/differentiable_model.h"
#include "riskmpc/core/types.h"

namespace riskmpc {

class SafetyLoss final : public DifferentiableModel {
 public:
  explicit SafetyLoss(double radius) : radius_(radius) {}
  int NumInputs() const override { return kStateDim + kObstacleDim; }
  int NumOutputs() const override { return 1; }
  bool Evaluate(const double* z, double* l, double* jacobian) const override {
    const double dx = z[kX] - z[kStateDim + kX];
    const double dy = z[kY] - z[kStateDim + kY];
    l[0] = radius_ * radius_ - dx * dx - dy * dy;
    if (jacobian != nullptr) {
      for (int i = 0; i < 8; ++i) jacobian[i] = 0.0;
      jacobian[kX] = -2.0 * dx;
      jacobian[kY] = -2.0 * dy;
      jacobian[kStateDim + kX] = 2.0 * dx;
      jacobian[kStateDim + kY] = 2.0 * dy;
    }
    return true;
  }
  double radius() const { return radius_; }

 private:
  double radius_;
};

}  // namespace riskmpc

#endif  // RISKMPC_CORE_SAFETY_LOSS_H_
