#include "riskmpc/core/geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace riskmpc {

double WrapAngle(double angle) {
  double a = std::fmod(angle + M_PI, 2.0 * M_PI);
  if (a <= 0.0) a += 2.0 * M_PI;
  return a - M_PI;
}

double OrientedBox::HalfDiagonal() const {
  return 0.5 * std::hypot(length, width);
}

namespace {

// Half-extent of box b projected on unit axis n.
double ProjectedRadius(const OrientedBox& b, const Point2& n) {
  const Point2 u(std::cos(b.heading), std::sin(b.heading));
  const Point2 w(-u.y(), u.x());
  return 0.5 * b.length * std::abs(n.dot(u)) +
         0.5 * b.width * std::abs(n.dot(w));
}

}  // namespace

bool BoxesOverlap(const OrientedBox& a, const OrientedBox& b) {
  const Point2 d = b.center - a.center;
  // For two rectangles the four edge normals are the only candidate
  // separating axes.
  for (const OrientedBox* box : {&a, &b}) {
    const Point2 u(std::cos(box->heading), std::sin(box->heading));
    for (const Point2& n : {u, Point2(-u.y(), u.x())}) {
      if (std::abs(d.dot(n)) > ProjectedRadius(a, n) + ProjectedRadius(b, n)) {
        return false;
      }
    }
  }
  return true;
}

Polyline::Polyline(std::vector<Point2> points) {
  for (const Point2& p : points) {
    if (points_.empty() || (p - points_.back()).norm() > 1e-9) {
      points_.push_back(p);
    }
  }
  cumulative_.assign(points_.size(), 0.0);
  for (size_t i = 1; i < points_.size(); ++i) {
    cumulative_[i] = cumulative_[i - 1] + (points_[i] - points_[i - 1]).norm();
  }
  // The first and the last segment in blocks of their own (they extend
  // beyond the ends, so their blocks are never skipped), the others in
  // blocks of kBlockSegments.
  const int segments = static_cast<int>(points_.size()) - 1;
  for (int first = 0; first < segments;) {
    Block b;
    b.first = first;
    b.last = first == 0 || first == segments - 1
                 ? first + 1
                 : std::min(segments - 1, first + kBlockSegments);
    first = b.last;
    Point2 lo = points_[b.first], hi = points_[b.first];
    for (int v = b.first; v <= b.last; ++v) {
      lo = lo.cwiseMin(points_[v]);
      hi = hi.cwiseMax(points_[v]);
    }
    b.center = 0.5 * (lo + hi);
    for (int v = b.first; v <= b.last; ++v) {
      b.radius = std::max(b.radius, (points_[v] - b.center).norm());
    }
    blocks_.push_back(b);
  }
}

int Polyline::SegmentAt(double s) const {
  const int n = static_cast<int>(points_.size());
  if (s <= 0.0) return 0;
  if (s >= length()) return n - 2;
  const auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), s);
  return std::clamp(static_cast<int>(it - cumulative_.begin()) - 1, 0, n - 2);
}

Point2 Polyline::TangentAt(double s) const {
  if (empty()) return Point2(1.0, 0.0);  // no segment: any unit vector
  const int i = SegmentAt(s);
  return (points_[i + 1] - points_[i]).normalized();
}

double Polyline::HeadingAt(double s) const {
  const Point2 t = TangentAt(s);
  return std::atan2(t.y(), t.x());
}

Point2 Polyline::PointAt(double s) const {
  if (empty()) return points_.empty() ? Point2::Zero() : points_[0];
  const int i = SegmentAt(s);
  return points_[i] + (s - cumulative_[i]) * TangentAt(s);
}

Polyline::Projection Polyline::Project(const Point2& p) const {
  return ProjectNear(p, -std::numeric_limits<double>::infinity(),
                     std::numeric_limits<double>::infinity());
}

double Polyline::SegmentProjection(const Point2& p, int i,
                                   Projection* out) const {
  const int n = static_cast<int>(points_.size());
  const Point2 a = points_[i];
  const Point2 ab = points_[i + 1] - a;
  const double seg = cumulative_[i + 1] - cumulative_[i];
  double t = ab.dot(p - a) / (seg * seg);
  // The first and last segments extend beyond the ends.
  const double lo = (i == 0) ? -std::numeric_limits<double>::infinity() : 0.0;
  const double hi =
      (i + 2 == n) ? std::numeric_limits<double>::infinity() : 1.0;
  t = std::clamp(t, lo, hi);
  const Point2 q = a + t * ab;
  const double d2 = (p - q).squaredNorm();
  if (out != nullptr) {
    out->s = cumulative_[i] + t * seg;
    out->point = q;
    const Point2 u = ab / seg;
    const Point2 r = p - q;
    out->lateral = u.x() * r.y() - u.y() * r.x();
  }
  return d2;
}

double Polyline::BlockLowerBound(const Point2& p, const Block& b,
                                 bool ends_too) const {
  const int segments = static_cast<int>(points_.size()) - 1;
  if (!ends_too && (b.first == 0 || b.last == segments)) return 0.0;
  // Each segment lies in the block's disc, so its true distance from p is
  // at least |p - c| - R. The slack, 1e-9 of the magnitudes involved, is far
  // more than the rounding of the projected point and of these operations
  // (a few 1e-16 of them), so a segment whose computed squared distance
  // could be below the bound is never skipped.
  const double dc = (p - b.center).norm();
  const double slack = 1e-9 * (1.0 + b.center.norm() + b.radius + dc);
  const double gap = dc - b.radius - slack;
  return gap > 0.0 ? gap * gap : 0.0;  // NaN p: 0, nothing skipped
}

Polyline::Projection Polyline::ProjectNear(const Point2& p, double s_min,
                                           double s_max) const {
  Projection best;
  const auto outside = [&](int first, int last) {
    return cumulative_[last] < s_min || cumulative_[first] > s_max;
  };
  // An upper bound on the nearest squared distance, from the block that
  // looks nearest, so that the scan below can skip far blocks from its
  // start. Only segments inside [s_min, s_max] count.
  double bound = std::numeric_limits<double>::infinity();
  int nearest = -1;
  double nearest_lb = std::numeric_limits<double>::infinity();
  for (int k = 0; k < static_cast<int>(blocks_.size()); ++k) {
    const Block& b = blocks_[k];
    if (outside(b.first, b.last)) continue;
    // The end blocks by their discs too: any block's segments give a true
    // bound, and the end segments' extensions would otherwise make the
    // first block look nearest to every point.
    const double lb = BlockLowerBound(p, b, /*ends_too=*/true);
    if (nearest < 0 || lb < nearest_lb) {
      nearest = k;
      nearest_lb = lb;
    }
  }
  if (nearest >= 0) {
    for (int i = blocks_[nearest].first; i < blocks_[nearest].last; ++i) {
      if (outside(i, i + 1)) continue;
      bound = std::min(bound, SegmentProjection(p, i, nullptr));
    }
  }
  // Every segment in order, as a plain scan would, less the blocks whose
  // bound exceeds the nearest distance: none of their segments can be the
  // first nearest one.
  double best_d2 = std::numeric_limits<double>::infinity();
  for (const Block& b : blocks_) {
    if (outside(b.first, b.last)) continue;
    if (BlockLowerBound(p, b, /*ends_too=*/false) > std::min(bound, best_d2)) {
      continue;
    }
    for (int i = b.first; i < b.last; ++i) {
      if (outside(i, i + 1)) continue;
      Projection candidate;
      const double d2 = SegmentProjection(p, i, &candidate);
      if (d2 < best_d2) {
        best_d2 = d2;
        best = candidate;
      }
    }
  }
  return best;
}

std::vector<Point2> Polyline::Resample(double spacing) const {
  std::vector<Point2> out;
  if (empty() || !(spacing > 0.0)) return out;
  const int count = static_cast<int>(std::floor(length() / spacing + 1e-9));
  out.reserve(count + 1);
  for (int i = 0; i <= count; ++i) out.push_back(PointAt(i * spacing));
  return out;
}

}  // namespace riskmpc
