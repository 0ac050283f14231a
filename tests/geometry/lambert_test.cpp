#include "geometry/lambert.h"

#include <gtest/gtest.h>

#include "geometry/polygon.h"

namespace penumbra {
namespace {

// Differential area parallel to an a x b rectangle at distance c, on the
// normal through one of its corners (Howell's catalog, configuration B-3).
double corner_parallel_closed_form(double a, double b, double c) {
  double A = a / c, B = b / c;
  double sa = std::sqrt(1 + A * A), sb = std::sqrt(1 + B * B);
  return (A / sa * std::atan(B / sa) + B / sb * std::atan(A / sb)) / (2 * kPi);
}

TEST(Lambert, MatchesCornerRectangleClosedForm) {
  const double cases[][3] = {{1, 1, 1}, {2, 0.5, 0.3}, {0.1, 3, 2}, {5, 5, 0.01}};
  for (const auto& c : cases) {
    double a = c[0], b = c[1], h = c[2];
    // Rectangle in z = h facing down (counter-clockwise seen from below).
    std::vector<Vec3> rect{{0, 0, h}, {0, b, h}, {a, b, h}, {a, 0, h}};
    double f = point_polygon_form_factor({0, 0, 0}, {0, 0, 1}, rect);
    // Both are closed forms in double precision: agreement to 1e-9 leaves
    // room only for rounding in atan2 / atan.
    EXPECT_NEAR(f, corner_parallel_closed_form(a, b, h), 1e-9) << a << " " << b << " " << h;
  }
}

TEST(Lambert, OneSidedAndClipped) {
  std::vector<Vec3> facing_up{{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  // The polygon faces away from the point below it: nothing.
  EXPECT_EQ(point_polygon_form_factor({0, 0, 0}, {0, 0, 1}, facing_up), 0.0);
  // A polygon crossing the point's tangent plane counts only above it: a
  // vertical unit square centred on the horizon of a point gives exactly
  // half of the factor of its upper half mirrored, i.e. the upper half alone.
  std::vector<Vec3> wall{{-1, 2, -1}, {1, 2, -1}, {1, 2, 1}, {-1, 2, 1}};
  std::vector<Vec3> upper{{-1, 2, 0}, {1, 2, 0}, {1, 2, 1}, {-1, 2, 1}};
  double fw = point_polygon_form_factor({0, 0, 0}, {0, 0, 1}, wall);
  double fu = point_polygon_form_factor({0, 0, 0}, {0, 0, 1}, upper);
  EXPECT_NEAR(fw, fu, 1e-15);
  EXPECT_GT(fu, 0);
}

TEST(Lambert, HemisphereOfCubeSumsToOne) {
  // From the centre of the floor of a unit cube the five other faces fill the
  // hemisphere: the factors sum to 1 (closure), up to rounding.
  Vec3 x{0.5, 0.5, 0};
  std::vector<std::vector<Vec3>> faces{
      {{0, 0, 1}, {0, 1, 1}, {1, 1, 1}, {1, 0, 1}},  // ceiling facing down
      {{0, 0, 0}, {0, 0, 1}, {1, 0, 1}, {1, 0, 0}},  // y = 0 facing +y
      {{0, 1, 0}, {1, 1, 0}, {1, 1, 1}, {0, 1, 1}},  // y = 1 facing -y
      {{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}},  // x = 0 facing +x
      {{1, 0, 0}, {1, 0, 1}, {1, 1, 1}, {1, 1, 0}},  // x = 1 facing -x
  };
  double sum = 0;
  for (const auto& f : faces) {
    ASSERT_GT(dot(newell_normal(f), x - f[0]), 0) << "test face should face the point";
    sum += point_polygon_form_factor(x, {0, 0, 1}, f);
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
}

}  // namespace
}  // namespace penumbra
