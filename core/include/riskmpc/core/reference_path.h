// The ego's reference: its lane centre with waypoints `spacing` metres
// apart, driven at the reference speed. Stage k of a horizon tracks waypoint
// k counted from the waypoint nearest the ego (the paper's scheme: 0.5 m
// spacing at Ts = 0.1 s is about 5 m/s).
//
//   riskmpc::ReferencePath ref(scenario);
//   std::vector<riskmpc::EgoState> p = ref.Horizon(x, 30);  // p[0..30]
//   double lateral = ref.Project(x).lateral;
#ifndef RISKMPC_CORE_REFERENCE_PATH_H_
#define RISKMPC_CORE_REFERENCE_PATH_H_

#include <random>
#include <vector>

#include "riskmpc/core/geometry.h"
#include "riskmpc/core/scenario.h"
#include "riskmpc/core/types.h"

namespace riskmpc {

class ReferencePath {
 public:
  explicit ReferencePath(const Scenario& scenario);
  ReferencePath(Polyline path, double speed, double spacing);

  // Reference states [x, y, phi, v] for stages k = 0..K; phi is unwrapped to
  // the branch nearest the ego heading (the reference code compared raw yaw).
  std::vector<EgoState> Horizon(const EgoState& x, int horizon) const;
  // Reference state at the projection of x (the closed-loop cost's p_t).
  EgoState Nearest(const EgoState& x) const;
  Polyline::Projection Project(const EgoState& x) const;
  // Unit left normal at arc length s.
  Point2 NormalAt(double s) const;

  const Polyline& path() const { return path_; }
  double speed() const { return speed_; }
  double spacing() const { return spacing_; }

 private:
  Polyline path_;
  double speed_;
  double spacing_;
};

}  // namespace riskmpc

#endif  // RISKMPC_CORE_REFERENCE_PATH_H_
