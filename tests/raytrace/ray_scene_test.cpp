// raytrace::RayScene's packet query (occluded_from) against its one-ray
// query (occluded) on the same segments: the same answers, and each ray's
// own far face ignored.
#include "raytrace/ray_scene.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <vector>

#include "support/scenes.h"
#include "util/rng.h"

namespace penumbra::raytrace {
namespace {

// 200 random triangles in the unit cube, 100,000 segments from 500 origins
// to random points: the packets of eight must answer as rays one at a time.
// Measured: 40,335 blocked, 0 of 100,000 disagree (a ray that grazes an edge could in
// principle fall either way in Embree's two kernels, so a handful would
// not be a bug; pinned at 10, 1e-4).
TEST(RayScene, PacketsFromOnePointAnswerAsRaysOneAtATime) {
  scene::Scene s;
  const int m = test::add_material(s, "grey", Rgb::all(0.5));
  Rng rng(7);
  auto point = [&] { return Vec3{rng.uniform(), rng.uniform(), rng.uniform()}; };
  for (int t = 0; t < 200; ++t) {
    const Vec3 a = point();
    const Vec3 b = a + Vec3{rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5} * 0.3;
    const Vec3 c = a + Vec3{rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5} * 0.3;
    if (length(cross(b - a, c - a)) < 1e-4) continue;
    test::add_face(s, {a, b, c}, m);
  }
  const RayScene rays(s);
  int disagree = 0, blocked_count = 0, total = 0;
  for (int o = 0; o < 500; ++o) {
    const Vec3 x = point();
    std::vector<Vec3> ends(200);
    std::vector<int> faces(200, -1);
    for (auto& e : ends) e = point();
    std::vector<std::uint8_t> blocked(ends.size());
    rays.occluded_from(x, -1, ends.data(), faces.data(), ends.size(), blocked.data());
    for (std::size_t k = 0; k < ends.size(); ++k) {
      const bool one = rays.occluded(x, ends[k]);
      disagree += one != bool(blocked[k]);
      blocked_count += one;
      ++total;
    }
  }
  std::printf("%d of %d segments blocked, %d answered differently in packets\n", blocked_count,
              total, disagree);
  EXPECT_GT(blocked_count, total / 10);  // the scene does block
  EXPECT_LT(blocked_count, total - total / 10);
  EXPECT_LE(disagree, 10);
}

// Each ray of a packet ignores its own far face (the face its end point
// lies on, which a one-ray query ignores whole): a wall between x and the
// ends blocks the rays that do not name it and none of those that do, in
// one packet.
TEST(RayScene, EachRayOfAPacketIgnoresItsOwnFarFace) {
  scene::Scene s;
  const int m = test::add_material(s, "grey", Rgb::all(0.5));
  const int wall = test::add_rect_z(s, -1, 1, -1, 1, 1, false, m);
  const RayScene rays(s);
  const Vec3 x{0, 0, 0};
  std::vector<Vec3> ends;
  std::vector<int> faces;
  for (int k = 0; k < 11; ++k) {
    ends.push_back({-0.5 + 0.1 * k, 0.3, 2.0});
    faces.push_back(k % 2 == 0 ? wall : -1);
  }
  std::vector<std::uint8_t> blocked(ends.size());
  rays.occluded_from(x, -1, ends.data(), faces.data(), ends.size(), blocked.data());
  for (std::size_t k = 0; k < ends.size(); ++k) {
    EXPECT_EQ(bool(blocked[k]), faces[k] < 0) << "segment " << k;
    EXPECT_EQ(bool(blocked[k]), rays.occluded(x, ends[k], -1, faces[k])) << "segment " << k;
  }
}

}  // namespace
}  // namespace penumbra::raytrace
