// Planar geometry for scenarios and metrics: oriented boxes with an exact
// overlap test (separating axes), and polylines with arc-length
// parametrisation and projection.
//
//   riskmpc::OrientedBox a{{0, 0}, 0.0, 4.69, 1.85};
//   riskmpc::OrientedBox b{{3, 1}, 0.5, 4.69, 1.85};
//   bool hit = riskmpc::BoxesOverlap(a, b);
//
//   riskmpc::Polyline lane({{0, 0}, {0, 100}});
//   riskmpc::Polyline::Projection p = lane.Project({0.5, 10});  // s = 10
#ifndef RISKMPC_CORE_GEOMETRY_H_
#define RISKMPC_CORE_GEOMETRY_H_

#include <Eigen/Core>
#include <vector>

namespace riskmpc {

using Point2 = Eigen::Vector2d;

// Wraps an angle to (-pi, pi].
double WrapAngle(double angle);

struct OrientedBox {
  Point2 center = Point2::Zero();
  double heading = 0.0;  // rad, direction of the length axis
  double length = 0.0;   // along heading [m]
  double width = 0.0;    // across heading [m]
  double HalfDiagonal() const;
};

// True when the closed boxes intersect (touching counts as overlap).
bool BoxesOverlap(const OrientedBox& a, const OrientedBox& b);

// A piecewise-linear curve parametrised by arc length s in [0, length()].
class Polyline {
 public:
  Polyline() = default;
  // Needs at least two points; consecutive duplicates are dropped.
  explicit Polyline(std::vector<Point2> points);

  bool empty() const { return points_.size() < 2; }
  double length() const {
    return cumulative_.empty() ? 0.0 : cumulative_.back();
  }
  const std::vector<Point2>& points() const { return points_; }

  // Point and unit tangent at arc length s (clamped to the ends; beyond the
  // ends the curve is extended along the end tangents).
  Point2 PointAt(double s) const;
  Point2 TangentAt(double s) const;
  double HeadingAt(double s) const;

  struct Projection {
    double s = 0.0;        // arc length of the nearest point
    double lateral = 0.0;  // signed offset, positive to the left
    Point2 point = Point2::Zero();
  };
  // The nearest point over all segments (the first segment among equally
  // near ones). Blocks of segments too far to hold it are skipped, with a
  // margin that keeps the result equal to a scan of every segment.
  Projection Project(const Point2& p) const;
  // Projection restricted to arc lengths in [s_min, s_max]: keeps the search
  // local on paths that come back near themselves.
  Projection ProjectNear(const Point2& p, double s_min, double s_max) const;

  // Points every `spacing` metres from s = 0 to the end.
  std::vector<Point2> Resample(double spacing) const;

 private:
  // Segments first .. last - 1 within radius of center (every vertex is).
  // The first and the last segment, which extend beyond the ends, have
  // blocks of their own, never skipped.
  struct Block {
    Point2 center = Point2::Zero();
    double radius = 0.0;
    int first = 0;
    int last = 0;
  };
  static constexpr int kBlockSegments = 32;
  int SegmentAt(double s) const;
  // Squared distance from p to segment i, and the projection onto it.
  double SegmentProjection(const Point2& p, int i, Projection* out) const;
  // A lower bound on the squared distance from p to any segment of block b
  // that SegmentProjection would compute: from the block's disc, and 0 for
  // the end blocks unless ends_too (then only a guide, not a bound).
  double BlockLowerBound(const Point2& p, const Block& b, bool ends_too) const;
  std::vector<Point2> points_;
  std::vector<double> cumulative_;
  std::vector<Block> blocks_;
};

}  // namespace riskmpc

#endif  // RISKMPC_CORE_GEOMETRY_H_
