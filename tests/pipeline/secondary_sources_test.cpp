// Critical curves of reflected light (pipeline/secondary_sources.h): the
// reflectors are ranked by their first-bounce power, checked against
// Howell's closed form for parallel squares, and a reflector's events with
// an occluder lie where similar triangles put them.
#include "pipeline/secondary_sources.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <set>

#include "pipeline/pipeline.h"
#include "support/scenes.h"

namespace penumbra {
namespace {

// Howell's C-11: the factor between two directly opposed parallel a x b
// rectangles at distance c.
double opposed_rectangles(double a, double b, double c) {
  const double x = a / c, y = b / c;
  const double sx = std::sqrt(1 + x * x), sy = std::sqrt(1 + y * y);
  return 2 / (M_PI * x * y) *
         (0.5 * std::log((1 + x * x) * (1 + y * y) / (1 + x * x + y * y)) + x * sy * std::atan(x / sy) +
          y * sx * std::atan(y / sx) - x * std::atan(x) - y * std::atan(y));
}

TEST(SecondarySources, StrongestReflectorsAreRankedByFirstBouncePower) {
  scene::Scene s;
  const int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb(10, 8, 6));
  const int grey = test::add_material(s, "grey", Rgb(0.5, 0.4, 0.3));
  test::add_rect_z(s, 0, 1, 0, 1, 1, false, lamp);                     // face 0, facing down
  const int floor = test::add_rect_z(s, 0, 1, 0, 1, 0, true, grey);  // under it
  // A wall beside them, facing the gap: some light, less than the floor.
  const int wall = test::add_face(s, {{1.5, 0, 0}, {1.5, 0, 1}, {1.5, 1, 1}, {1.5, 1, 0}}, grey);
  // Above the lamp, facing up: the lamp's back never reaches it.
  test::add_rect_z(s, 0, 1, 0, 1, 1.5, true, grey);
  const auto sources = pipeline::strongest_reflectors(s, 8);
  ASSERT_EQ(sources.size(), 2u);  // the dark face reflects nothing
  EXPECT_EQ(sources[0].face, floor);
  EXPECT_EQ(sources[1].face, wall);
  EXPECT_GT(sources[0].power, sources[1].power);
  // The floor's mean irradiance is M F (reciprocity, equal areas). The
  // estimate is the mean of the exact irradiance at the centroids of 128
  // pieces of the floor, a midpoint rule: measured 0.16% from the closed
  // form; pinned at 0.5%.
  const double f = opposed_rectangles(1, 1, 1);
  for (int c = 0; c < 3; ++c) {
    const double exact = s.materials[grey].reflectance[c] * s.materials[lamp].exitance[c] * f;
    EXPECT_NEAR(sources[0].radiosity[c], exact, 5e-3 * exact) << "channel " << c;
    if (c == 0)
      std::printf("floor's first-bounce radiosity %.3f%% from Howell's\n",
                  100 * (sources[0].radiosity[c] - exact) / exact);
  }
  EXPECT_NEAR(sources[0].power, sources[0].radiosity[0] + sources[0].radiosity[1] + sources[0].radiosity[2],
              1e-12);  // unit area
  EXPECT_EQ(pipeline::strongest_reflectors(s, 1).size(), 1u);
}

// A lit square reflector [0, 1]^2 at z = 0 facing up, an occluder
// [0.4, 0.6]^2 at z = 0.5 and a ceiling at z = 1 facing down. The lines
// from the reflector's edges x = 0 and x = 1 through the occluder's edges
// x = 0.4 and x = 0.6 meet the ceiling at x = 2 * 0.4 - 0 = 0.8,
// 2 * 0.4 - 1 = -0.2, 1.2 and 0.2 (and the same in y): the reflector's
// events are segments on those eight lines, and nothing else.
TEST(SecondarySources, EventsOfAReflectorLieWhereItsOutlineAndTheOccludersMeet) {
  scene::Scene s;
  const int grey = test::add_material(s, "grey", Rgb::all(0.5));
  const int black = test::add_material(s, "black", Rgb::all(0));  // reflects nothing
  const int reflector = test::add_rect_z(s, 0, 1, 0, 1, 0, true, grey);
  test::add_rect_z(s, 0.4, 0.6, 0.4, 0.6, 0.5, false, black);
  const int ceiling = test::add_rect_z(s, -1, 2, -1, 2, 1, false, black);
  // A point light low beside the reflector lights it (points occlude
  // nothing, and the copy's lights are off).
  s.point_lights.push_back({{0.5, -1.0, 0.3}, Rgb::all(1.0), "test light"});
  const auto sources = pipeline::strongest_reflectors(s, 1);
  ASSERT_EQ(sources.size(), 1u);
  ASSERT_EQ(sources[0].face, reflector);
  const auto segments = pipeline::secondary_segments(s, sources, {}, nullptr);
  const std::set<double> lines = {-0.2, 0.2, 0.8, 1.2};
  std::set<std::pair<int, double>> found;  // (axis, value)
  int on_ceiling = 0;
  for (const auto& c : segments) {
    EXPECT_EQ(c.emitter, reflector);
    if (c.face != ceiling) continue;
    ++on_ceiling;
    const Vec3 a = s.faces[ceiling].frame.to_world(c.a), b = s.faces[ceiling].frame.to_world(c.b);
    bool matched = false;
    for (int axis = 0; axis < 2 && !matched; ++axis)
      for (double v : lines) {
        const double pa = axis == 0 ? a.x : a.y, pb = axis == 0 ? b.x : b.y;
        // Similar triangles in doubles: rounding only.
        if (std::abs(pa - v) < 1e-9 && std::abs(pb - v) < 1e-9) {
          found.insert({axis, v});
          matched = true;
          break;
        }
      }
    EXPECT_TRUE(matched) << "segment " << a << " - " << b;
  }
  EXPECT_GT(on_ceiling, 0);
  EXPECT_EQ(found.size(), 8u);
}

// The solve takes them in, and stats count them: a mesh with the
// reflector's events has more elements, and its critical segments name the
// reflector.
TEST(SecondarySources, SolveMeshesThem) {
  scene::Scene s = test::lit_floor();
  pipeline::RunOptions o;
  o.basis = basis::Kind::kLinear;
  o.max_edge = 0.25;
  const pipeline::Solution plain = pipeline::run(s, o);
  o.secondary_sources = 1;
  const pipeline::Solution with = pipeline::run(s, o);
  ASSERT_EQ(with.discontinuity.secondary.size(), 1u);
  const int reflector = with.discontinuity.secondary[0].face;
  EXPECT_FALSE(s.material_of(reflector).emits());
  std::size_t named = 0;
  for (const auto& c : with.critical) named += c.emitter == reflector;
  EXPECT_GT(named, 0u);
  EXPECT_EQ(with.critical.size(), plain.critical.size() + named);
  EXPECT_GT(with.mesh.elements.size(), plain.mesh.elements.size());
  for (std::size_t k = 1; k < with.critical.size(); ++k)
    EXPECT_LE(with.critical[k - 1].face, with.critical[k].face);  // sorted by face
}

}  // namespace
}  // namespace penumbra
