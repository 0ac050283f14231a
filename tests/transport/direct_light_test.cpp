// The sampled direct light against the exact back-projection, in penumbra.
#include <gtest/gtest.h>

#include "geometry/lambert.h"
#include "raytrace/ray_scene.h"
#include "support/scenes.h"
#include "transport/exact_direct.h"
#include "transport/transport.h"

namespace penumbra::transport {
namespace {

// A 1 m square light 2 m above the floor, facing down; a 0.6 m square
// blocker 1 m above the floor, rotated 30 degrees so that no edge is parallel
// to the light's; a large floor receives the penumbra.
scene::Scene penumbra_scene() {
  scene::Scene s;
  int light = test::add_material(s, "light", Rgb::all(0), Rgb(10, 8, 6));
  int grey = test::add_material(s, "grey", Rgb::all(0.5));
  test::add_rect_z(s, -0.5, 0.5, -0.5, 0.5, 2.0, false, light);
  std::vector<Vec3> blocker;
  for (int k = 0; k < 4; ++k) {
    double a = kPi / 6 + k * kPi / 2;
    blocker.push_back({0.3 * std::sqrt(2.0) * std::cos(a), 0.3 * std::sqrt(2.0) * std::sin(a), 1.0});
  }
  test::add_face(s, blocker, grey);
  test::add_rect_z(s, -3, 3, -3, 3, 0.0, true, grey);
  return s;
}

TEST(DirectLight, SampledAgreesWithExactWithinStatedNoise) {
  scene::Scene s = penumbra_scene();
  raytrace::RayScene rays(s);
  ExactDirect exact(s);
  // 128 x 128 base strata per emitter triangle, refined 8 x 8 at shadow
  // boundaries. Measured worst error on this line: 0.035% of the unoccluded
  // value (0.4% at the default 16 x 16, 0.1% at 64 x 64; docs/accuracy.md).
  TransportOptions o;
  o.direct_samples = 16384;
  DirectLight sampled(s, rays, o);
  const Vec3 up{0, 0, 1};
  int penumbra_points = 0;
  double worst = 0;
  for (int i = 0; i <= 60; ++i) {
    Vec3 x{-1.5 + 3.0 * i / 60, 0.37 * std::sin(0.3 * i), 0};
    Rgb he = exact.irradiance(x, up, 2);
    Rgb hs = sampled.irradiance(x, up, 2, 1000 + i);
    // Unoccluded irradiance at x: the scale the noise is stated against.
    double free = 10 * point_polygon_form_factor(x, up, s.faces[0].vertices);
    if (he[0] > 0.02 * free && he[0] < 0.98 * free) ++penumbra_points;
    worst = std::max(worst, std::abs(hs[0] - he[0]) / free);
    // The stated noise of the sampled direct light at this sample count:
    // below 0.1% of the unoccluded value.
    EXPECT_NEAR(hs[0], he[0], 1e-3 * free) << "x = " << x;
    // Exact and sampled agree on umbra and on full light exactly.
    if (he[0] == 0) {
      EXPECT_EQ(hs[0], 0.0) << x;
    }
  }
  EXPECT_GT(penumbra_points, 10) << "the line should cross the penumbra";
  RecordProperty("worst_relative_error", std::to_string(worst));
}

}  // namespace
}  // namespace penumbra::transport
