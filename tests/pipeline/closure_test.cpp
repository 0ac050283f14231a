// Reflectance 1: accepted by the loaders with a warning, refused by a solve
// with interreflection only where faces of reflectance 1 keep all their light
// (pipeline/closure.h), never by a direct-only solve.
#include <gtest/gtest.h>

#include "raytrace/ray_scene.h"
#include "pipeline/closure.h"
#include "pipeline/pipeline.h"
#include "support/scenes.h"
#include "util/error.h"

namespace penumbra::pipeline {
namespace {

RunOptions quick() {
  RunOptions o;
  o.mesh = "uniform";
  o.basis = basis::Kind::kConstant;
  o.max_edge = 1.0 / 3;
  return o;
}

// The closed furnace cube of reflectance 1: every face sees only the others,
// so K has spectral radius 1 and B = E / (1 - rho) has no finite value.
TEST(ReflectanceOne, ClosedBoxIsRefusedNamingTheChannel) {
  scene::Scene s;
  const int m = test::add_material(s, "white", Rgb(0.5, 1, 0.5), Rgb::all(1));
  test::add_box(s, {0, 0, 0}, {1, 1, 1}, true, m, 0);
  const raytrace::RayScene rays(s);
  const auto closed = closed_reflectors(s, rays);
  ASSERT_TRUE(closed.has_value());
  EXPECT_EQ(closed->channel, 1);  // green is the channel of reflectance 1
  EXPECT_EQ(closed->faces.size(), s.faces.size());
  try {
    run(s, quick());
    ADD_FAILURE() << "the closed box of reflectance 1 was solved";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("reflectance 1 in green"), std::string::npos) << e.what();
  }
  // The first bounce alone is finite: B = E + rho H_direct.
  RunOptions direct = quick();
  direct.transport.direct_only = true;
  EXPECT_NO_THROW(run(s, direct));
}

// One face of the box below 1 drains the rest (through the others), so the
// solve converges: the spectral radius is below 1. The furnace's closed
// form does not hold (the reflectances differ), but every B is finite and
// at least the emission.
TEST(ReflectanceOne, OneAbsorbingFaceDrainsTheBox) {
  scene::Scene s;
  const int one = test::add_material(s, "white", Rgb::all(1), Rgb::all(1));
  test::add_box(s, {0, 0, 0}, {1, 1, 1}, true, one, 0);
  const int grey = test::add_material(s, "grey", Rgb::all(0.5), Rgb::all(1));
  s.faces[0].material = grey;
  const raytrace::RayScene rays(s);
  EXPECT_FALSE(closed_reflectors(s, rays).has_value());
  const Solution sol = run(s, quick());
  EXPECT_TRUE(sol.converged);
  for (const Rgb& b : sol.radiosity)
    for (int c = 0; c < 3; ++c) {
      EXPECT_TRUE(std::isfinite(b[c]));
      EXPECT_GE(b[c], 1.0);
    }
}

// An open box (no lid) of reflectance 1 under a lamp: light leaves through
// the top, so the solve converges. A floor of reflectance 1 seeing only the
// outside and the lamp: its B is its irradiance (rho = 1), gathered exactly.
TEST(ReflectanceOne, OpenBoxAndLoneFloorAreSolved) {
  scene::Scene s;
  const int one = test::add_material(s, "white", Rgb::all(1));
  const int lamp = test::add_material(s, "lamp", Rgb::all(0.5), Rgb::all(10));
  test::add_box(s, {0, 0, 0}, {1, 1, 1}, true, one, 0);
  // Drop the lid (the face at z = 1 facing down) and hang a lamp above.
  for (std::size_t f = 0; f < s.faces.size(); ++f)
    if (s.faces[f].normal.z < -0.5) {
      s.faces.erase(s.faces.begin() + std::ptrdiff_t(f));
      break;
    }
  test::add_rect_z(s, 0.4, 0.6, 0.4, 0.6, 0.9, false, lamp);
  const raytrace::RayScene rays(s);
  EXPECT_FALSE(closed_reflectors(s, rays).has_value());
  const Solution sol = run(s, quick());
  EXPECT_TRUE(sol.converged);

  scene::Scene floor;
  const int w = test::add_material(floor, "white", Rgb::all(1));
  test::add_rect_z(floor, 0, 1, 0, 1, 0, true, w);
  floor.point_lights.push_back({{0.5, 0.5, 1}, Rgb::all(1), "light"});
  const Solution f = run(floor, quick());
  EXPECT_TRUE(f.converged);
  // B = rho H = H exactly (nothing else reflects onto it); to rounding.
  for (std::size_t i = 0; i < f.radiosity.size(); ++i)
    EXPECT_NEAR(f.radiosity[i][0], f.irradiance[i][0], 1e-12 * f.irradiance[i][0]);
}

// A closed box of reflectance 1 facing in, inside a room of lower
// reflectance: the room drains, the inner box does not (nothing of it
// reaches the room), and only its faces are named.
TEST(ReflectanceOne, OnlyTheClosedSetIsNamed) {
  scene::Scene s;
  const int grey = test::add_material(s, "grey", Rgb::all(0.5), Rgb::all(1));
  const int one = test::add_material(s, "white", Rgb::all(1));
  test::add_box(s, {-2, -2, -2}, {3, 3, 3}, true, grey, 0);
  test::add_box(s, {0, 0, 0}, {1, 1, 1}, true, one, 1);
  // A box of reflectance 1 facing out drains into the room.
  test::add_box(s, {1.5, 1.5, 1.5}, {2, 2, 2}, false, one, 2);
  const raytrace::RayScene rays(s);
  const auto closed = closed_reflectors(s, rays);
  ASSERT_TRUE(closed.has_value());
  EXPECT_EQ(closed->faces.size(), 6u);
  for (int f : closed->faces) EXPECT_EQ(s.faces[std::size_t(f)].object, 1) << f;
}

}  // namespace
}  // namespace penumbra::pipeline
