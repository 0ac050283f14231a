// is_convex_ccw and is_convex (geometry/polygon.h): the convexity tests of
// the exact direct light's occluder pieces and of the EEE pass's blocking
// faces, on polygons whose answer is known by construction.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "geometry/polygon.h"

namespace penumbra {
namespace {

std::vector<Vec2> reversed(std::vector<Vec2> p) {
  std::reverse(p.begin(), p.end());
  return p;
}

// A regular n-gon counter-clockwise turns left at every vertex; clockwise,
// right at every one. Every turn's cross product is at least about
// sin(2 pi / n) (1 / n^2 of the radius squared), far above rounding: the
// answers cannot depend on it.
TEST(Convexity, RegularPolygonsEitherWayRound) {
  for (const int n : {3, 4, 5, 8, 64, 255}) {
    std::vector<Vec2> p;
    for (int k = 0; k < n; ++k)
      p.push_back({2 + std::cos(2 * kPi * k / n), -1 + std::sin(2 * kPi * k / n)});
    EXPECT_TRUE(is_convex_ccw(p)) << n;
    EXPECT_TRUE(is_convex(p)) << n;
    EXPECT_FALSE(is_convex_ccw(reversed(p))) << n;
    EXPECT_TRUE(is_convex(reversed(p))) << n;
  }
}

// Straight turns are allowed: a square with a vertex in the middle of a
// side (exactly on it: 0.5 is exact) and one repeated vertex.
TEST(Convexity, StraightTurnsAndRepeatedVerticesAreAllowed) {
  const std::vector<Vec2> square{{0, 0}, {0.5, 0}, {1, 0}, {1, 1}, {1, 1}, {0, 1}};
  EXPECT_TRUE(is_convex_ccw(square));
  EXPECT_TRUE(is_convex(square));
  EXPECT_FALSE(is_convex_ccw(reversed(square)));
  EXPECT_TRUE(is_convex(reversed(square)));
}

// An L-shape (one reflex corner) and a bow tie (self-crossing: turns both
// ways) are convex neither way round.
TEST(Convexity, ReflexCornerOrSelfCrossingIsNot) {
  const std::vector<Vec2> l{{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  const std::vector<Vec2> bow{{0, 0}, {1, 1}, {1, 0}, {0, 1}};
  for (const auto& p : {l, reversed(l), bow, reversed(bow)}) {
    EXPECT_FALSE(is_convex_ccw(p));
    EXPECT_FALSE(is_convex(p));
  }
}

}  // namespace
}  // namespace penumbra
