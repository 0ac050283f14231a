// No light under a resting box with linear and quadratic elements and full
// interreflection: the DOFs collocated just inside the box's footprint (inset
// off the contact curve, basis/dofs.h) must not see through the box's walls.
// Their shadow rays start within the inset of a wall, so the inset has to
// exceed the ray tracer's skipped first stretch (collocation_inset_for).
#include <gtest/gtest.h>

#include "basis/basis.h"
#include "pipeline/pipeline.h"
#include "support/scenes.h"

namespace penumbra::pipeline {
namespace {

// A 4 m floor, a 1 m box standing on it, a wall behind it lit by a square
// lamp: the wall reflects light towards the box, whose wall blocks it from
// the floor under the box.
scene::Scene box_on_floor() {
  scene::Scene s;
  int grey = test::add_material(s, "grey", Rgb::all(0.6));
  int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(10));
  test::add_rect_z(s, -2, 2, -2, 2, 0, true, grey, 0);
  test::add_box(s, {-0.5, -0.5, 0}, {0.5, 0.5, 1}, false, grey, 1);
  // Wall at x = 1.5 facing -x.
  test::add_face(s, {{1.5, -2, 0}, {1.5, -2, 2}, {1.5, 2, 2}, {1.5, 2, 0}}, grey, 2);
  test::add_rect_z(s, 0.5, 1.4, -0.45, 0.45, 2.5, false, lamp, 3);
  return s;
}

void expect_dark_under_box(basis::Kind kind) {
  scene::Scene s = box_on_floor();
  RunOptions o;
  o.mesh = "discontinuity";
  o.basis = kind;
  o.max_edge = 0.25;
  Solution sol = run(s, o);
  ASSERT_TRUE(sol.converged);
  ASSERT_GT(sol.discontinuity.curves.contact_segments, 0u);
  int inside = 0;
  double worst = 0;
  for (int j = 0; j < sol.dofs.count(); ++j) {
    if (sol.dofs.face[j] != 0) continue;
    const Vec3& p = sol.dofs.point[j];
    if (std::abs(p.x) >= 0.5 || std::abs(p.y) >= 0.5) continue;
    ++inside;
    worst = std::max(worst, sol.irradiance[j].max_component());
  }
  EXPECT_GT(inside, 4);
  // Every ray from under the box ends inside it: H is exactly 0 (direct
  // light by back-projection is 0 there, every visibility sample blocked).
  EXPECT_EQ(worst, 0.0) << "irradiance under the box";
  // And the field 1 mm inside the footprint edge facing the lit wall.
  basis::Locator locate(sol.mesh, s.faces.size());
  auto field = [&](const Vec3& p) {
    auto at = locate.locate(0, s.faces[0].frame.to_local(p));
    return basis::evaluate(kind, sol.dofs, sol.radiosity, sol.nodal_radiosity, at);
  };
  for (double y : {-0.3, 0.0, 0.27}) {
    Rgb b = field({0.499, y, 0});
    EXPECT_EQ(b.max_component(), 0.0) << "at y = " << y;
  }
  // Outside it the floor is lit (direct light from the lamp).
  EXPECT_GT(field({0.501, 0.0, 0}).max_component(), 0.1);
}

TEST(LinearContact, NoLightUnderRestingBoxWithLinearElements) {
  expect_dark_under_box(basis::Kind::kLinear);
}
TEST(LinearContact, NoLightUnderRestingBoxWithQuadraticElements) {
  expect_dark_under_box(basis::Kind::kQuadratic);
}

}  // namespace
}  // namespace penumbra::pipeline
