// Training sets for the learned models, built from observed trajectories:
// the ego residual g(x, u) = x(t+1) - f(x(t), u(t)) against a nominal model
// f (paper Sec. III-A), and obstacle transitions xi(t) -> xi(t+1) as the
// next state or its one-step increment. Heading differences are wrapped to
// (-pi, pi], so a heading crossing +-pi does not look like a 2 pi jump.
//
//   riskmpc::KinematicBicycleModel f;
//   riskmpc::GpDataset data;
//   std::string error;
//   riskmpc::BuildResidualDataset(states, inputs, f, /*window=*/50, &data,
//                                 &error);  // inputs rows [x, u], targets g
#ifndef RISKMPC_LEARNING_GP_DATASET_H_
#define RISKMPC_LEARNING_GP_DATASET_H_

#include <string>
#include <vector>

#include "riskmpc/core/differentiable_model.h"
#include "riskmpc/core/types.h"

namespace riskmpc {

// One sample per row, oldest first.
struct GpDataset {
  Matrix inputs;   // M x n_in
  Matrix targets;  // M x n_out
  int size() const { return static_cast<int>(inputs.rows()); }
};

// states has T + 1 entries x(0..T), inputs T entries u(0..T-1). Row t:
// input [x(t), u(t)], target x(t+1) - f(x(t), u(t)). window > 0 keeps the
// last `window` transitions (0: all). nominal maps [x (4), u (2)] to x+ (4).
bool BuildResidualDataset(const std::vector<EgoState>& states,
                          const std::vector<Input>& inputs,
                          const DifferentiableModel& nominal, int window,
                          GpDataset* data, std::string* error);

enum class ObstacleTarget {
  kIncrement,  // xi(t+1) - xi(t)  (the paper's code; GpTransitionModel default)
  kNextState,  // xi(t+1)
};

// states has T + 1 >= 2 entries; row t: input xi(t), target per `target`.
bool BuildObstacleDataset(const std::vector<ObstacleState>& states,
                          ObstacleTarget target, int window, GpDataset* data,
                          std::string* error);

}  // namespace riskmpc

#endif  // RISKMPC_LEARNING_GP_DATASET_H_
