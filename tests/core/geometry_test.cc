#include "riskmpc/core/geometry.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace riskmpc {
namespace {

TEST(BoxesOverlap, SeparatedAxisAlignedBoxesDoNotOverlap) {
  OrientedBox a{{0, 0}, 0.0, 4.0, 2.0};
  OrientedBox b{{4.01, 0}, 0.0, 4.0, 2.0};
  EXPECT_FALSE(BoxesOverlap(a, b));
}

TEST(BoxesOverlap, TouchingBoxesCountAsOverlap) {
  OrientedBox a{{0, 0}, 0.0, 4.0, 2.0};
  OrientedBox b{{4.0, 0}, 0.0, 4.0, 2.0};
  EXPECT_TRUE(BoxesOverlap(a, b));
  OrientedBox c{{0, 2.0}, 0.0, 4.0, 2.0};
  EXPECT_TRUE(BoxesOverlap(a, c));
}

TEST(BoxesOverlap, RotatedBoxCornerReachesOnlyWhenCloseEnough) {
  // A unit square rotated 45 degrees has its corner sqrt(2)/2 from centre.
  OrientedBox a{{0, 0}, 0.0, 2.0, 2.0};
  const double reach = 1.0 + std::sqrt(2.0) / 2.0;
  OrientedBox b{{reach - 0.01, 0}, M_PI / 4, 1.0, 1.0};
  OrientedBox c{{reach + 0.01, 0}, M_PI / 4, 1.0, 1.0};
  EXPECT_TRUE(BoxesOverlap(a, b));
  EXPECT_FALSE(BoxesOverlap(a, c));
}

TEST(BoxesOverlap, DiagonalNeighboursSeparatedOnlyByARotatedAxis) {
  // Centre distances below the sum of half-diagonals, yet separated: the
  // circle test would call this a collision, the box test must not.
  OrientedBox a{{0, 0}, 0.0, 4.69, 1.85};
  OrientedBox b{{0, 1.9}, 0.0, 4.69, 1.85};
  EXPECT_FALSE(BoxesOverlap(a, b));
  EXPECT_LT((a.center - b.center).norm(), a.HalfDiagonal() + b.HalfDiagonal());
}

TEST(BoxesOverlap, IsSymmetric) {
  OrientedBox a{{0.3, -0.2}, 0.7, 4.69, 1.85};
  for (double x = -6; x <= 6; x += 0.37) {
    for (double h = 0; h < 3.2; h += 0.5) {
      OrientedBox b{{x, 0.5 * x}, h, 3.0, 1.0};
      EXPECT_EQ(BoxesOverlap(a, b), BoxesOverlap(b, a));
    }
  }
}

TEST(Polyline, ProjectsOntoTheNearestSegmentWithSignedOffset) {
  Polyline line({{0, 0}, {10, 0}, {10, 10}});
  EXPECT_DOUBLE_EQ(line.length(), 20.0);
  auto p = line.Project({5, 1});
  EXPECT_NEAR(p.s, 5.0, 1e-12);
  EXPECT_NEAR(p.lateral, 1.0, 1e-12);  // left of an eastbound segment
  auto q = line.Project({11, 5});
  EXPECT_NEAR(q.s, 15.0, 1e-12);
  EXPECT_NEAR(q.lateral, -1.0, 1e-12);  // right of a northbound segment
}

TEST(Polyline, ExtendsBeyondItsEndsAlongTheEndTangents) {
  Polyline line({{0, 0}, {10, 0}});
  EXPECT_NEAR(line.PointAt(12.0).x(), 12.0, 1e-12);
  EXPECT_NEAR(line.Project({-3, 0}).s, -3.0, 1e-12);
}

// The projection of a scan over every segment (the oracle for the blocked
// search): the first segment with the smallest distance.
Polyline::Projection ScanEverySegment(const std::vector<Point2>& pts,
                                      const Point2& p, double s_min,
                                      double s_max) {
  const int n = static_cast<int>(pts.size());
  std::vector<double> cum(n, 0.0);
  for (int i = 1; i < n; ++i)
    cum[i] = cum[i - 1] + (pts[i] - pts[i - 1]).norm();
  Polyline::Projection best;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int i = 0; i + 1 < n; ++i) {
    if (cum[i + 1] < s_min || cum[i] > s_max) continue;
    const Point2 ab = pts[i + 1] - pts[i];
    const double seg = cum[i + 1] - cum[i];
    const double lo = i == 0 ? -std::numeric_limits<double>::infinity() : 0.0;
    const double hi =
        i + 2 == n ? std::numeric_limits<double>::infinity() : 1.0;
    const double t = std::clamp(ab.dot(p - pts[i]) / (seg * seg), lo, hi);
    const Point2 q = pts[i] + t * ab;
    const double d2 = (p - q).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best.s = cum[i] + t * seg;
      best.point = q;
      const Point2 u = ab / seg, r = p - q;
      best.lateral = u.x() * r.y() - u.y() * r.x();
    }
  }
  return best;
}

// Winding random walks of 2 to 700 points, which pass near themselves, and
// queries on them, beside them, far off and beyond both ends, over the
// whole path and in windows: the blocked search finds the scan's point.
// (The two sit in different translation units, so where the compiler fuses
// multiply-adds may differ: the values are compared to 1e-9, which only the
// same segment, or an equally near point, meets.)
TEST(Polyline, ProjectionFindsTheSamePointAsAScanOfEverySegment) {
  std::mt19937_64 rng(21);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int near_queries_on_long_paths = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int n = trial < 5 ? 2 + trial : 30 + static_cast<int>(670 * u(rng));
    std::vector<Point2> pts;
    Point2 x(100.0 * g(rng), 100.0 * g(rng));
    double heading = 0.0;
    for (int i = 0; i < n; ++i) {
      pts.push_back(x);
      heading += 0.4 * g(rng);
      x += (0.1 + 2.0 * u(rng)) * Point2(std::cos(heading), std::sin(heading));
    }
    const Polyline line(pts);
    ASSERT_EQ(line.points().size(), pts.size());
    for (int q = 0; q < 200; ++q) {
      const Point2 near = pts[static_cast<int>(u(rng) * (n - 1))];
      const double spread = q % 4 == 0 ? 300.0 : (q % 4 == 1 ? 10.0 : 1.0);
      const Point2 p = near + spread * Point2(g(rng), g(rng));
      double s_min = -std::numeric_limits<double>::infinity();
      double s_max = std::numeric_limits<double>::infinity();
      if (q % 3 == 0) {
        s_min = line.length() * (u(rng) - 0.2);
        s_max = s_min + line.length() * 0.5 * u(rng);
      }
      const Polyline::Projection want = ScanEverySegment(pts, p, s_min, s_max);
      const Polyline::Projection got = line.ProjectNear(p, s_min, s_max);
      EXPECT_NEAR(got.s, want.s, 1e-9) << "trial " << trial << ", query " << q;
      EXPECT_NEAR(got.lateral, want.lateral, 1e-9)
          << "trial " << trial << ", query " << q;
      EXPECT_NEAR((got.point - want.point).norm(), 0.0, 1e-9)
          << "trial " << trial << ", query " << q;
      near_queries_on_long_paths += spread == 1.0 && n > 100 ? 1 : 0;
    }
  }
  // The queries the blocks are for (close to a long path) were asked.
  EXPECT_GT(near_queries_on_long_paths, 1000);
}

TEST(Polyline, ProjectionOfANonFinitePointIsTheScansToo) {
  const Polyline line({{0, 0}, {10, 0}, {10, 10}, {20, 10}});
  for (double bad : {std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
    const Polyline::Projection got = line.Project({bad, 1.0});
    const Polyline::Projection want = ScanEverySegment(
        line.points(), {bad, 1.0}, -std::numeric_limits<double>::infinity(),
        std::numeric_limits<double>::infinity());
    EXPECT_EQ(std::isnan(got.s), std::isnan(want.s)) << bad;
    if (!std::isnan(want.s)) {
      EXPECT_EQ(got.s, want.s) << bad;
    }
  }
}

TEST(Polyline, ResamplesAtTheRequestedSpacing) {
  Polyline line({{0, 0}, {0, 10}});
  auto pts = line.Resample(0.5);
  ASSERT_EQ(pts.size(), 21u);
  EXPECT_NEAR(pts[3].y(), 1.5, 1e-12);
}

TEST(WrapAngle, MapsIntoMinusPiToPi) {
  EXPECT_NEAR(WrapAngle(3 * M_PI), M_PI, 1e-12);
  EXPECT_NEAR(WrapAngle(-0.5), -0.5, 1e-12);
  EXPECT_NEAR(WrapAngle(2 * M_PI + 0.25), 0.25, 1e-12);
}

}  // namespace
}  // namespace riskmpc
