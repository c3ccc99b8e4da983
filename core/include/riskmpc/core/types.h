// Basic vector types shared by every module.
//
// The ego state is [x, y, phi, v] (position in m, heading in rad, speed in
// m/s), the input is [a, delta] (acceleration in m/s^2, front steering angle
// in rad), and an obstacle state is [x, y, phi, v] as well.
//
//   riskmpc::EgoState x(0.0, 0.0, 0.0, 5.0);
//   riskmpc::Input u(0.5, 0.01);
#ifndef RISKMPC_CORE_TYPES_H_
#define RISKMPC_CORE_TYPES_H_

#include <Eigen/Core>

namespace riskmpc {

inline constexpr int kStateDim = 4;     // [x, y, phi, v]
inline constexpr int kInputDim = 2;     // [a, delta]
inline constexpr int kObstacleDim = 4;  // [x, y, phi, v]

using EgoState = Eigen::Matrix<double, kStateDim, 1>;
using Input = Eigen::Matrix<double, kInputDim, 1>;
using ObstacleState = Eigen::Matrix<double, kObstacleDim, 1>;
using StateMatrix = Eigen::Matrix<double, kStateDim, kStateDim>;
using Vector = Eigen::VectorXd;
using Matrix = Eigen::MatrixXd;
// Row-major dynamic matrix, the layout of every Jacobian buffer in riskmpc.
using RowMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

enum StateIndex { kX = 0, kY = 1, kPhi = 2, kV = 3 };
enum InputIndex { kAccel = 0, kSteer = 1 };

}  // namespace riskmpc

#endif  // RISKMPC_CORE_TYPES_H_
