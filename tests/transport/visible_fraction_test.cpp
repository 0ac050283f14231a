// The kernel-weighted visible fraction of a triangle seen past a blocker, for
// constant elements (transport::visible_fraction) and as the sums of the P1
// and P2 occluded node moments (transport::node_moments), against the exact
// occluded factor by back-projection (transport::ExactDirect, itself checked
// against Howell's closed forms in exact_direct_test.cpp) over Lambert's
// unoccluded factor.
//
// Why a test of its own: a fraction that counts rays without their kernel
// weight still lies in [0, 1], is 1 where nothing occludes and 0 in umbra, so
// the furnace, closure and reciprocity checks cannot see it; only a penumbra
// where the kernel varies across the triangle does. Here the kernel changes
// by a factor of 16 over the triangle, and the blocker hides the part
// around the point's zenith, where the kernel is largest: the area fraction
// differs from the kernel-weighted one by over 0.2 (asserted below, so the
// test is known to tell them apart).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>

#include "geometry/lambert.h"
#include "raytrace/ray_scene.h"
#include "support/scenes.h"
#include "transport/exact_direct.h"
#include "transport/higher_order_transport.h"
#include "transport/transport.h"
#include "util/rng.h"

namespace penumbra::transport {
namespace {

// A point on the floor at the origin, a 2 m triangle 1 m above it facing
// down with one corner just past the zenith, and a 0.4 m square blocker
// halfway up whose shadow on the triangle is the 0.8 m square around the
// zenith.
struct ShadowCase {
  scene::Scene s;
  int floor, blocker, tri;
  Vec3 x{0, 0, 0}, n{0, 0, 1};
  Vec3 a{-0.3, -0.3, 1}, b{-0.3, 1.7, 1}, c{1.7, -0.3, 1};
  double bx0 = -0.15, bx1 = 0.25, by0 = -0.15, by1 = 0.25;  // the blocker, z = 0.5
  ShadowCase() {
    int grey = test::add_material(s, "grey", Rgb::all(0.5));
    floor = test::add_rect_z(s, -2, 2, -2, 2, 0, true, grey);
    blocker = test::add_rect_z(s, bx0, bx1, by0, by1, 0.5, false, grey);
    tri = test::add_face(s, {a, b, c}, grey);
  }
  // True if the segment x -> y crosses the blocker (analytic, no ray tracer).
  bool blocked(const Vec3& y) const {
    const Vec3 p = x + (y - x) * ((0.5 - x.z) / (y.z - x.z));
    return p.x > bx0 && p.x < bx1 && p.y > by0 && p.y < by1;
  }
};

struct Oracle {
  double fraction = 0;       // exact occluded factor over the unoccluded one
  double unoccluded = 0;     // Lambert's factor
  double area_fraction = 0;  // the visible share of the triangle's area
};

Oracle oracle_of(const ShadowCase& sc) {
  Oracle o;
  ExactDirect exact(sc.s);
  o.unoccluded = point_polygon_form_factor(sc.x, sc.n, {sc.a, sc.b, sc.c});
  o.fraction = exact.visible_form_factor(sc.x, sc.n, sc.floor, sc.tri) / o.unoccluded;
  // The unweighted fraction, by uniform samples of the triangle and the
  // analytic shadow test (1e6 samples: standard error below 5e-4).
  Rng rng(11);
  const int samples = 1000000;
  int seen = 0;
  for (int k = 0; k < samples; ++k) {
    double u = rng.uniform(), v = rng.uniform();
    if (u + v > 1) u = 1 - u, v = 1 - v;
    seen += !sc.blocked(sc.a + (sc.b - sc.a) * u + (sc.c - sc.a) * v);
  }
  o.area_fraction = double(seen) / samples;
  return o;
}

// Mean and standard error of the mean of `runs` values of f(seed).
template <class F>
std::array<double, 2> mean_and_error(int runs, F&& f) {
  double sum = 0, sum2 = 0;
  for (int r = 0; r < runs; ++r) {
    const double v = f(std::uint64_t(1000 + r));
    sum += v;
    sum2 += v * v;
  }
  const double mean = sum / runs;
  return {mean, std::sqrt(std::max(0.0, sum2 / runs - mean * mean) / (runs - 1))};
}

// The estimators are ratios of sums over 16 x 16 rays (Sum w V / Sum w):
// their bias is of the order of their variance over the 256 rays, below 1e-4
// here; 200 runs give the mean a standard error of about 7e-4. The tolerance
// is four standard errors plus that bias (a false alarm about once in 10^4
// runs of the test, with fixed seeds: never, once it passes).
constexpr int kStrata = 16, kRuns = 200;
constexpr double kBias = 1e-4;

TEST(VisibleFraction, ConstantElementMatchesExactBackProjection) {
  ShadowCase sc;
  const Vec3 tn = sc.s.faces[sc.tri].normal;
  raytrace::RayScene rays(sc.s);
  const Oracle o = oracle_of(sc);
  // A real penumbra, and one where counting rays without their weight is
  // wrong by far more than the tolerance.
  ASSERT_GT(o.fraction, 0.1);
  ASSERT_LT(o.fraction, 0.9);
  ASSERT_GT(std::abs(o.area_fraction - o.fraction), 0.2)
      << "area " << o.area_fraction << " exact " << o.fraction;
  const auto [mean, se] = mean_and_error(kRuns, [&](std::uint64_t seed) {
    Rng rng(seed);
    return visible_fraction(rays, sc.x, sc.n, sc.floor, sc.a, sc.b, sc.c, tn, sc.tri, kStrata, rng);
  });
  std::printf("exact fraction %.5f, estimate %.5f (standard error %.1e), area fraction %.5f\n",
              o.fraction, mean, se, o.area_fraction);
  EXPECT_NEAR(mean, o.fraction, 4 * se + kBias)
      << "standard error " << se << ", area fraction " << o.area_fraction;
}

TEST(VisibleFraction, LinearAndQuadraticMomentsSumToTheExactOccludedFactor) {
  // The P1 moments are the per-corner fractions times the corners' kernel
  // moments, which sum to the occluded factor (each corner's ratio estimates
  // the visible share of its own weighted moment); the P2 moments sum to the
  // factor times the kernel-weighted fraction (architecture.md, the control
  // variate). Both in units of the unoccluded factor, with the tolerance of
  // the constant test (the moments' own integration error, 1e-5 of the
  // factor, is far below it).
  ShadowCase sc;
  const Vec3 tn = sc.s.faces[sc.tri].normal;
  raytrace::RayScene rays(sc.s);
  const Oracle o = oracle_of(sc);
  for (int nodes : {3, 6}) {
    SCOPED_TRACE(nodes == 3 ? "P1" : "P2");
    const auto [mean, se] = mean_and_error(kRuns, [&](std::uint64_t seed) {
      Rng rng(seed);
      const std::array<double, 6> m = node_moments(rays, sc.x, sc.n, sc.floor, {sc.a, sc.b, sc.c},
                                                   tn, sc.tri, o.unoccluded, nodes, kStrata, rng);
      double sum = 0;
      for (double v : m) sum += v;
      return sum / o.unoccluded;
    });
    std::printf(
        "%s: moments sum to %.5f of the unoccluded factor (standard error %.1e), exact "
        "%.5f\n",
        nodes == 3 ? "P1" : "P2", mean, se, o.fraction);
    EXPECT_NEAR(mean, o.fraction, 4 * se + kBias) << "standard error " << se;
  }
}

}  // namespace
}  // namespace penumbra::transport
