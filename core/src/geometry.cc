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

Polyline::Projection Polyline::ProjectNear(const Point2& p, double s_min,
                                           double s_max) const {
  Projection best;
  double best_d2 = std::numeric_limits<double>::infinity();
  const int n = static_cast<int>(points_.size());
  for (int i = 0; i + 1 < n; ++i) {
    if (cumulative_[i + 1] < s_min || cumulative_[i] > s_max) continue;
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
    if (d2 < best_d2) {
      best_d2 = d2;
      best.s = cumulative_[i] + t * seg;
      best.point = q;
      const Point2 u = ab / seg;
      const Point2 r = p - q;
      best.lateral = u.x() * r.y() - u.y() * r.x();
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
