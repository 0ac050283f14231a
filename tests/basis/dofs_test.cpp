// DOFs of linear elements (basis/dofs.h): shared across ordinary edges and
// curves of degree 1 and 2, split across degree-0 curves, collocation points
// inset off the face boundary and off degree-0 curves.
#include "basis/dofs.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "basis/basis.h"
#include "mesh/mesh.h"
#include "support/scenes.h"

namespace penumbra {
namespace {

// Signed side of a point with respect to the line x = 0.5 (the curve used below).
double side(const Vec3& p) { return p.x - 0.5; }

TEST(Dofs, UniformMeshHasOneDofPerVertexAndPartitionsTheArea) {
  auto s = test::unit_square();
  auto m = mesh::uniform_mesh(s, 0.2);
  auto d = basis::linear_dofs(m);
  ASSERT_EQ(d.count(), int(m.vertices.size()));
  double support = 0;
  for (int j = 0; j < d.count(); ++j) {
    support += d.support_area[j];
    EXPECT_EQ(d.split[j], 0);
    const Vec3& v = m.vertices[d.vertex[j]].position;
    const double dist = length(d.point[j] - v);
    const bool boundary = v.x == 0 || v.x == 1 || v.y == 0 || v.y == 1;
    if (boundary) {
      // Inset by kInset times the shortest edge (at most 0.2 here), and inside the face.
      EXPECT_GT(dist, 0);
      EXPECT_LE(dist, basis::kInset * 0.2 * (1 + 1e-9));
      EXPECT_GT(d.point[j].x, 0);
      EXPECT_LT(d.point[j].x, 1);
      EXPECT_GT(d.point[j].y, 0);
      EXPECT_LT(d.point[j].y, 1);
    } else {
      EXPECT_EQ(dist, 0);
    }
  }
  // The hat functions partition unity: their integrals add up to the area
  // (sums of areas / 3: rounding only).
  EXPECT_NEAR(support, 1.0, 1e-12);
  for (std::size_t e = 0; e < m.elements.size(); ++e)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(d.vertex[d.corner[e][k]], m.elements[e].v[k]);
}

// A curve across the square at x = 0.5 of the given degree: degree 0 splits
// every vertex on it into two DOFs, one per side; degree 1 and 2 do not.
void check_curve(int degree) {
  auto s = test::unit_square();
  auto m = mesh::discontinuity_mesh(s, {test::segment(s, {0.5, 0, 0}, {0.5, 1, 0}, degree)}, 0.25);
  auto d = basis::linear_dofs(m);
  std::map<int, int> dofs_per_vertex;
  for (int j = 0; j < d.count(); ++j) ++dofs_per_vertex[d.vertex[j]];
  int on_curve = 0;
  for (std::size_t v = 0; v < m.vertices.size(); ++v) {
    // Vertices on the curve are on it exactly (the mesher keeps input points).
    const bool on = std::abs(side(m.vertices[v].position)) < 1e-12;
    on_curve += on;
    EXPECT_EQ(dofs_per_vertex[int(v)], on && degree == 0 ? 2 : 1) << "vertex " << v;
  }
  EXPECT_GE(on_curve, 5);  // 0.25 edges on a unit curve
  if (degree != 0) return;
  // Each DOF of a split vertex serves elements of one side only, and its
  // collocation point lies on that side.
  for (std::size_t e = 0; e < m.elements.size(); ++e) {
    const double s_e = side(m.elements[e].centroid);
    for (int k = 0; k < 3; ++k) {
      int j = d.corner[e][k];
      if (!d.split[j]) continue;
      EXPECT_GT(side(d.point[j]) * s_e, 0) << "element " << e << " corner " << k;
      // Its point lies in the element it names.
      const auto& el = m.elements[d.element[j]];
      EXPECT_GT(side(el.centroid) * s_e, 0);
    }
  }
}

TEST(Dofs, DegreeZeroCurveSplitsVerticesOnIt) { check_curve(0); }
TEST(Dofs, DegreeOneCurveKeepsContinuity) { check_curve(1); }
TEST(Dofs, DegreeTwoCurveKeepsContinuity) { check_curve(2); }

// A degree-0 curve that ends inside the face: the vertices inside it split,
// its inner end does not (the function is continuous around the end).
TEST(Dofs, DanglingDegreeZeroCurveSplitsOnlyAlongIt) {
  auto s = test::unit_square();
  auto m = mesh::discontinuity_mesh(s, {test::segment(s, {0.5, 0, 0}, {0.5, 0.6, 0}, 0)}, 0.2);
  auto d = basis::linear_dofs(m);
  std::map<int, int> dofs_per_vertex;
  for (int j = 0; j < d.count(); ++j) ++dofs_per_vertex[d.vertex[j]];
  bool saw_end = false;
  for (std::size_t v = 0; v < m.vertices.size(); ++v) {
    const Vec3& p = m.vertices[v].position;
    const bool on = std::abs(side(p)) < 1e-12 && p.y < 0.6 + 1e-12;
    const bool end = on && std::abs(p.y - 0.6) < 1e-12;
    saw_end = saw_end || end;
    const bool inner = on && !end;
    EXPECT_EQ(dofs_per_vertex[int(v)], inner ? 2 : 1) << "vertex at " << p.x << "," << p.y;
  }
  EXPECT_TRUE(saw_end);
}

// The foot of a box's vertical edge on the floor: two degree-0 curves (the
// footprint's sides) meet at a corner, and degree-2 curves (the edge's EV
// wedges) fan out from it. The light's limit at the corner depends on the
// direction it is approached from, so every element there has its own DOF;
// a degree-1 curve that crosses a degree-0 curve instead keeps one DOF per
// side at the crossing.
TEST(Dofs, CurvesFanningOutOfADegreeZeroCornerSplitEveryElement) {
  auto s = test::unit_square();
  const Vec3 corner{0.5, 0.5, 0};
  auto m = mesh::discontinuity_mesh(
      s,
      {test::segment(s, corner, {1, 0.5, 0}, 0), test::segment(s, corner, {0.5, 1, 0}, 0),
       test::segment(s, corner, {0, 0.2, 0}, 2), test::segment(s, corner, {0.2, 0, 0}, 2),
       test::segment(s, corner, {0, 0.45, 0}, 1),
       // A degree-1 line crossing the footprint's side x = 0.5 at y = 0.8.
       test::segment(s, {0.3, 0.8, 0}, {0.7, 0.8, 0}, 1)},
      0.2);
  auto d = basis::linear_dofs(m);
  int at_corner = 0, elements_at_corner = 0, at_crossing = 0;
  for (int j = 0; j < d.count(); ++j) {
    const Vec3& p = m.vertices[std::size_t(d.vertex[j])].position;
    if (length(p - corner) < 1e-12) ++at_corner;
    if (length(p - Vec3{0.5, 0.8, 0}) < 1e-12) ++at_crossing;
  }
  for (const auto& e : m.elements)
    for (int v : e.v) elements_at_corner += length(m.vertices[std::size_t(v)].position - corner) < 1e-12;
  EXPECT_GE(elements_at_corner, 5);
  EXPECT_EQ(at_corner, elements_at_corner);
  EXPECT_EQ(at_crossing, 2);
  // Each corner DOF's point lies in its own element, just off the corner.
  for (int j = 0; j < d.count(); ++j) {
    if (length(m.vertices[std::size_t(d.vertex[j])].position - corner) > 1e-12) continue;
    const mesh::Element& e = m.elements[std::size_t(d.element[j])];
    EXPECT_NE(std::find(e.v.begin(), e.v.end(), d.vertex[j]), e.v.end());
    EXPECT_GT(length(d.point[j] - corner), 0);
    EXPECT_LT(length(d.point[j] - corner), 1e-5);
  }
}

// Gouraud's display step averages per DOF: a field that is 1 left of a
// degree-0 curve and 3 right of it is shown exactly on both sides.
TEST(Dofs, AveragesKeepJumpsAcrossDegreeZeroCurves) {
  auto s = test::unit_square();
  auto m = mesh::discontinuity_mesh(s, {test::segment(s, {0.5, 0, 0}, {0.5, 1, 0}, 0)}, 0.25);
  auto d = basis::linear_dofs(m);
  std::vector<Rgb> values;
  for (const auto& el : m.elements) values.push_back(Rgb::all(side(el.centroid) < 0 ? 1.0 : 3.0));
  auto nodal = basis::dof_averages(m, d, values);
  basis::Locator locate(m, 1);
  for (double x : {0.5 - 1e-4, 0.5 + 1e-4})
    for (double y : {0.1, 0.37, 0.9}) {
      auto at = locate.locate(0, s.faces[0].frame.to_local({x, y, 0}));
      Rgb b = basis::evaluate(basis::Kind::kGouraud, d, values, nodal, at);
      // Every DOF of a side averages only that side's elements, all equal.
      EXPECT_NEAR(b[0], x < 0.5 ? 1.0 : 3.0, 1e-12);
    }
}

}  // namespace
}  // namespace penumbra
