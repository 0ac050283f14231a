// box_hidden_by_polygon (geometry/polygon2_cgal.h): one planar polygon hides
// a whole box from a point. Checked against segments traced in the test
// itself: from the point to many points of the box, each crossing the
// polygon's plane where a winding number (not the library's even-odd rule)
// says whether it is inside.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "geometry/polygon.h"
#include "geometry/polygon2_cgal.h"
#include "util/rng.h"

namespace penumbra {
namespace {

// Winding number of a closed 2-D polygon around p, from the sum of the
// angles its edges subtend: ±1 inside a simple polygon, 0 outside.
int winding(const std::vector<Vec2>& poly, const Vec2& p) {
  double sum = 0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vec2 a = poly[i] - p, b = poly[(i + 1) % poly.size()] - p;
    sum += std::atan2(a.x * b.y - a.y * b.x, a.x * b.x + a.y * b.y);
  }
  return int(std::lround(sum / (2 * kPi)));
}

struct Wall {
  std::vector<Vec3> vertices;
  Frame frame;
  std::vector<Vec2> local;
  explicit Wall(std::vector<Vec3> v) : vertices(std::move(v)) {
    frame = Frame::of_polygon(vertices);
    local = to_local(frame, vertices);
  }
};

// Polygons in the plane z = 0, given by their (x, y).
Wall wall(const std::vector<Vec2>& xy) {
  std::vector<Vec3> v;
  for (const Vec2& p : xy) v.push_back({p.x, p.y, 0});
  return Wall(v);
}

Bounds3 box(const Vec3& lo, const Vec3& hi) {
  Bounds3 b;
  b.extend(lo);
  b.extend(hi);
  return b;
}

// Do all segments from x to n^3 points of the box (a grid with its corners)
// cross the wall's plane inside the wall?
bool all_segments_blocked(const Wall& w, const Vec3& x, const Bounds3& b, int n = 9) {
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const Vec3 d = b.diagonal();
        const Vec3 y = b.lo + Vec3{d.x * i / (n - 1), d.y * j / (n - 1), d.z * k / (n - 1)};
        const double hx = w.frame.height(x), hy = w.frame.height(y);
        if (!(hx * hy < 0)) return false;  // the segment does not reach the plane
        const Vec3 p = x + (y - x) * (hx / (hx - hy));
        if (winding(w.local, w.frame.to_local(p)) == 0) return false;
      }
  return true;
}

const Vec3 kEye{0, 0, 1};

TEST(BoxHiddenByPolygon, BoxBehindTheMiddleOfAWallIsHidden) {
  const Wall w = wall({{-2, -2}, {2, -2}, {2, 2}, {-2, 2}});
  const Bounds3 b = box({-0.3, -0.3, -1.5}, {0.3, 0.3, -0.5});
  ASSERT_TRUE(all_segments_blocked(w, kEye, b));
  EXPECT_TRUE(box_hidden_by_polygon(kEye, b, w.frame, w.local, 1e-6));
  // The same from the other side of the wall, and for a wall wound the
  // other way round: the test does not depend on either.
  const Wall reversed = wall({{-2, 2}, {2, 2}, {2, -2}, {-2, -2}});
  EXPECT_TRUE(box_hidden_by_polygon(kEye, b, reversed.frame, reversed.local, 1e-6));
  const Bounds3 above = box({-0.3, -0.3, 0.5}, {0.3, 0.3, 1.5});
  EXPECT_TRUE(box_hidden_by_polygon({0, 0, -1}, above, w.frame, w.local, 1e-6));
}

TEST(BoxHiddenByPolygon, BoxOnThePointsSideOrAcrossThePlaneIsNot) {
  const Wall w = wall({{-2, -2}, {2, -2}, {2, 2}, {-2, 2}});
  EXPECT_FALSE(box_hidden_by_polygon(kEye, box({-0.3, -0.3, 0.2}, {0.3, 0.3, 0.5}), w.frame, w.local, 1e-6));
  EXPECT_FALSE(box_hidden_by_polygon(kEye, box({-0.3, -0.3, -0.5}, {0.3, 0.3, 0.1}), w.frame, w.local, 1e-6));
  // A point on the plane sees nothing through it.
  EXPECT_FALSE(box_hidden_by_polygon({0, 0, 0}, box({-0.3, -0.3, -1}, {0.3, 0.3, -0.5}), w.frame, w.local,
                                     1e-6));
}

TEST(BoxHiddenByPolygon, BoxSeenPastTheEdgeIsNot) {
  const Wall w = wall({{-2, -2}, {2, -2}, {2, 2}, {-2, 2}});
  // Behind the wall, but seen past its edge: the corner (2.5, y, -0.2)
  // projects to x = 2.5 / 1.2 > 2.
  const Bounds3 b = box({1.5, -0.3, -0.5}, {2.5, 0.3, -0.2});
  ASSERT_FALSE(all_segments_blocked(w, kEye, b));
  EXPECT_FALSE(box_hidden_by_polygon(kEye, b, w.frame, w.local, 1e-6));
}

// A wall with a door (a U-shaped, non-convex polygon): a box whose eight
// corners all project onto the wall but whose middle is seen through the
// door is not hidden; that needs the edges' crossing test, not only the
// corners'. A box behind one of the door's sides is hidden.
TEST(BoxHiddenByPolygon, BoxSeenThroughADoorIsNot) {
  const Wall w = wall({{-2, -2}, {-0.1, -2}, {-0.1, 1}, {0.1, 1}, {0.1, -2}, {2, -2}, {2, 2}, {-2, 2}});
  const Bounds3 across = box({-0.6, -0.3, -1.5}, {0.6, 0.3, -0.5});
  ASSERT_FALSE(all_segments_blocked(w, kEye, across));
  EXPECT_FALSE(box_hidden_by_polygon(kEye, across, w.frame, w.local, 1e-6));
  const Bounds3 beside = box({-1.2, -0.3, -1.5}, {-0.6, 0.3, -0.5});
  ASSERT_TRUE(all_segments_blocked(w, kEye, beside));
  EXPECT_TRUE(box_hidden_by_polygon(kEye, beside, w.frame, w.local, 1e-6));
}

// The margin: a box whose shadow comes within it of the wall's edge is not
// called hidden (shadow rays do not test their last 1e-6 of the scene's
// size, and a crossing that close to an edge is within float rounding).
TEST(BoxHiddenByPolygon, ShadowWithinTheMarginOfTheEdgeIsNot) {
  const Wall w = wall({{-2, -2}, {2, -2}, {2, 2}, {-2, 2}});
  // Projected from (0, 0, 1) onto z = 0, a corner at depth z = -0.5 lands
  // at x / 1.5: the shadow reaches x = 1.998.
  const Bounds3 b = box({0.5, -0.3, -1}, {2.997, 0.3, -0.5});
  EXPECT_TRUE(box_hidden_by_polygon(kEye, b, w.frame, w.local, 1e-3));
  EXPECT_FALSE(box_hidden_by_polygon(kEye, b, w.frame, w.local, 3e-3));
}

// Random star-shaped (mostly non-convex) walls, points and boxes: whenever
// the function says hidden, every traced segment is blocked; and it says
// hidden often enough that this is not vacuous.
TEST(BoxHiddenByPolygon, NeverCallsAVisibleBoxHidden) {
  Rng rng(20261222);
  int hidden = 0, blocked = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const int n = 3 + int(rng.uniform() * 10);
    std::vector<Vec2> xy;
    for (int k = 0; k < n; ++k) {
      const double a = 2 * kPi * (k + 0.8 * rng.uniform()) / n, r = 0.4 + 1.6 * rng.uniform();
      xy.push_back({r * std::cos(a), r * std::sin(a)});
    }
    const Wall w = wall(xy);
    const Vec3 x{rng.uniform() - 0.5, rng.uniform() - 0.5, 0.2 + 2 * rng.uniform()};
    const Vec3 lo{2 * rng.uniform() - 1, 2 * rng.uniform() - 1, -0.1 - 2 * rng.uniform()};
    const Vec3 size{0.05 + 0.6 * rng.uniform(), 0.05 + 0.6 * rng.uniform(), 0.05 + rng.uniform()};
    const Bounds3 b = box(lo, lo + size);
    const bool said = box_hidden_by_polygon(x, b, w.frame, w.local, 1e-9);
    const bool truth = all_segments_blocked(w, x, b);
    if (said) {
      ++hidden;
      EXPECT_TRUE(truth) << "trial " << trial;
    }
    blocked += truth;
  }
  std::printf("%d boxes called hidden, %d with every traced segment blocked\n", hidden, blocked);
  // Measured: 1,601 of the 3,000 boxes called hidden, of 1,602 whose 729
  // traced segments are all blocked (the one left over is a shadow that
  // passes a wall's vertex closer than the traced grid resolves). Pinned:
  // more than 1,400 called hidden, and at most 1% of the blocked ones missed.
  EXPECT_GT(hidden, 1400);
  EXPECT_GE(hidden, blocked - blocked / 100);
}

}  // namespace
}  // namespace penumbra
