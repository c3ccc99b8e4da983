#include "riskmpc/core/reference_path.h"

#include <cmath>

namespace riskmpc {
namespace {
Polyline BuildEgoPath(const Scenario& s) {
  std::mt19937_64 rng(0);  // the ego path has no random segments
  return s.ego.path.Build(rng);
}

double Unwrap(double angle, double near) {
  return near + WrapAngle(angle - near);
}
}  // namespace

ReferencePath::ReferencePath(const Scenario& scenario)
    : ReferencePath(BuildEgoPath(scenario), scenario.ego.reference_speed,
                    scenario.ego.waypoint_spacing) {}

ReferencePath::ReferencePath(Polyline path, double speed, double spacing)
    : path_(std::move(path)), speed_(speed), spacing_(spacing) {}

Polyline::Projection ReferencePath::Project(const EgoState& x) const {
  return path_.Project(x.head<2>());
}

Point2 ReferencePath::NormalAt(double s) const {
  const Point2 t = path_.TangentAt(s);
  return Point2(-t.y(), t.x());
}

std::vector<EgoState> ReferencePath::Horizon(const EgoState& x,
                                             int horizon) const {
  const double s_near = Project(x).s;
  // Nearest waypoint index, then one waypoint per stage.
  const double s0 = std::round(s_near / spacing_) * spacing_;
  std::vector<EgoState> out(horizon + 1);
  double heading = x[kPhi];
  for (int k = 0; k <= horizon; ++k) {
    const double s = s0 + k * spacing_;
    const Point2 p = path_.PointAt(s);
    heading = Unwrap(path_.HeadingAt(s), heading);
    out[k] = EgoState(p.x(), p.y(), heading, speed_);
  }
  return out;
}

EgoState ReferencePath::Nearest(const EgoState& x) const {
  const Polyline::Projection p = Project(x);
  return EgoState(p.point.x(), p.point.y(),
                  Unwrap(path_.HeadingAt(p.s), x[kPhi]), speed_);
}

}  // namespace riskmpc
