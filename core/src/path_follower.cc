#include "riskmpc/core/path_follower.h"

#include <algorithm>
#include <cmath>

namespace riskmpc {

bool PathFollower::Options::IsValid(std::string* error) const {
  if (!(lookahead_base > 0.0) || !(lookahead_gain >= 0.0) ||
      !(speed_gain > 0.0) || !(wheelbase > 0.0)) {
    if (error)
      *error = "PathFollower::Options: gains and wheelbase must be positive";
    return false;
  }
  return limits.IsValid(error);
}

bool PathFollower::Reset(const Scenario& scenario, std::string* error) {
  if (!options_.IsValid(error)) return false;
  reference_ = std::make_unique<ReferencePath>(scenario);
  if (reference_->path().empty()) {
    if (error) *error = "PathFollower: the reference path is empty";
    return false;
  }
  return true;
}

Input PathFollower::Compute(const std::vector<Observation>& history,
                            StageReport* report) {
  const Observation& obs = history.back();
  const EgoState& x = obs.ego;
  if (!x.allFinite()) {  // brake straight on a bad observation
    if (report) report->fallback = true;
    return options_.limits.Clamp(
        Input(-options_.limits.max_accel, obs.last_input[kSteer]),
        obs.last_input);
  }
  const double s = reference_->Project(x).s;
  const double look = options_.lookahead_base + options_.lookahead_gain * x[kV];
  const Point2 target = reference_->path().PointAt(s + look);
  const Point2 d = target - x.head<2>();
  const double alpha = WrapAngle(std::atan2(d.y(), d.x()) - x[kPhi]);
  const double delta = std::atan(2.0 * options_.wheelbase * std::sin(alpha) /
                                 std::max(d.norm(), 1e-3));
  const double a = options_.speed_gain * (reference_->speed() - x[kV]);
  if (report) report->termination = "none";
  return options_.limits.Clamp(Input(a, delta), obs.last_input);
}

}  // namespace riskmpc
