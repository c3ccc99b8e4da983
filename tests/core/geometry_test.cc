#include "riskmpc/core/geometry.h"

#include <gtest/gtest.h>

#include <cmath>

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
