// DOFs and shape functions of quadratic (P2) elements (basis/dofs.h,
// basis/basis.h): the vertex DOFs of P1 plus one DOF per edge midpoint,
// shared across ordinary edges and curves of degree 1 and 2, split across
// degree-0 curves, collocation points inset off the face boundary and off
// degree-0 curves; b reproduces quadratics and is continuous where the DOFs
// are shared.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "basis/basis.h"
#include "basis/dofs.h"
#include "mesh/mesh.h"
#include "support/scenes.h"
#include "util/rng.h"

namespace penumbra {
namespace {

// Signed side of a point with respect to the line x = 0.5 (the curve used below).
double side(const Vec3& p) { return p.x - 0.5; }

bool on_square_boundary(const Vec3& p) { return p.x == 0 || p.x == 1 || p.y == 0 || p.y == 1; }

// The undirected edges of a mesh, counted from its elements.
std::map<std::pair<int, int>, int> edge_uses(const mesh::Mesh& m) {
  std::map<std::pair<int, int>, int> uses;
  for (const auto& el : m.elements)
    for (int k = 0; k < 3; ++k) {
      int a = el.v[k], b = el.v[(k + 1) % 3];
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  return uses;
}

TEST(QuadraticDofs, UniformMeshHasOneDofPerVertexAndPerEdge) {
  auto s = test::unit_square();
  auto m = mesh::uniform_mesh(s, 0.2);
  auto d = basis::quadratic_dofs(m);
  auto p1 = basis::linear_dofs(m);
  const auto uses = edge_uses(m);
  ASSERT_EQ(d.count(), int(m.vertices.size() + uses.size()));
  ASSERT_EQ(d.node.size(), m.elements.size());
  EXPECT_EQ(d.corner, p1.corner);  // the vertex DOFs are P1's, numbered alike
  double support = 0;
  for (int j = 0; j < d.count(); ++j) {
    support += d.support_area[j];
    EXPECT_EQ(d.split[j], 0);
    const double dist = length(d.point[j] - d.position[j]);
    if (on_square_boundary(d.position[j])) {
      // Inset by kInset times an edge (at most 0.2 here), and inside the face.
      EXPECT_GT(dist, 0) << "DOF " << j;
      EXPECT_LE(dist, basis::kInset * 0.2 * (1 + 1e-9));
      EXPECT_GT(d.point[j].x, 0);
      EXPECT_LT(d.point[j].x, 1);
      EXPECT_GT(d.point[j].y, 0);
      EXPECT_LT(d.point[j].y, 1);
    } else {
      EXPECT_EQ(dist, 0) << "DOF " << j;
    }
    // The collocation point lies in the element the DOF names (barycentrics
    // >= 0 up to rounding).
    const auto& el = m.elements[d.element[j]];
    Vec3 p[3];
    for (int k = 0; k < 3; ++k) p[k] = m.vertices[el.v[k]].position;
    for (int k = 0; k < 3; ++k) {
      Vec3 e = p[(k + 1) % 3] - p[k], q = d.point[j] - p[k];
      EXPECT_GE(e.x * q.y - e.y * q.x, -1e-15) << "DOF " << j << " edge " << k;
    }
  }
  // Corner functions integrate to 0, midpoint functions to a third of each
  // element: the supports add up to the area (sums of areas / 3: rounding).
  EXPECT_NEAR(support, 1.0, 1e-12);
  std::set<int> seen;
  for (std::size_t e = 0; e < m.elements.size(); ++e) {
    const auto& el = m.elements[e];
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(d.vertex[d.node[e][k]], el.v[k]);
      EXPECT_EQ(d.support_area[d.node[e][k]], 0.0);
      const int j = d.node[e][3 + k];
      EXPECT_EQ(d.vertex[j], -1);
      // Midpoint of edge k = v[k] -> v[k+1], exactly.
      Vec3 mid = (m.vertices[el.v[k]].position + m.vertices[el.v[(k + 1) % 3]].position) * 0.5;
      EXPECT_EQ(d.position[j], mid);
      seen.insert(j);
    }
  }
  // Every midpoint DOF is used, by two elements inside and by one on the
  // boundary: as many as the mesh has edges.
  EXPECT_EQ(seen.size(), uses.size());
}

// Midpoint DOFs per edge, by the edge's midpoint.
std::map<std::pair<double, double>, int> midpoint_dofs(const basis::Dofs& d) {
  std::map<std::pair<double, double>, int> n;
  for (int j = 0; j < d.count(); ++j)
    if (d.vertex[j] < 0) ++n[{d.position[j].x, d.position[j].y}];
  return n;
}

// A curve across the square at x = 0.5 of the given degree: degree 0 splits
// every vertex and every edge midpoint on it into two DOFs, one per side;
// degree 1 and 2 do not.
void check_curve(int degree) {
  auto s = test::unit_square();
  auto m = mesh::discontinuity_mesh(s, {test::segment(s, {0.5, 0, 0}, {0.5, 1, 0}, degree)}, 0.25);
  auto d = basis::quadratic_dofs(m);
  int on_curve = 0;
  for (const auto& [mid, count] : midpoint_dofs(d)) {
    // Edges on the curve lie on it exactly (the mesher keeps input points).
    const bool on = mid.first == 0.5;
    on_curve += on;
    EXPECT_EQ(count, on && degree == 0 ? 2 : 1) << "midpoint " << mid.first << "," << mid.second;
  }
  EXPECT_GE(on_curve, 4);  // 0.25 edges on a unit curve
  for (std::size_t e = 0; e < m.elements.size(); ++e) {
    const double s_e = side(m.elements[e].centroid);
    for (int k = 3; k < 6; ++k) {
      int j = d.node[e][k];
      const bool on = d.position[j].x == 0.5;
      EXPECT_EQ(bool(d.split[j]), on && degree == 0);
      if (!on) continue;
      if (degree == 0) {
        // Each DOF of a split midpoint serves one side only, is collocated
        // on that side, in its own element, kInset of the edge away.
        EXPECT_EQ(d.element[j], int(e));
        EXPECT_GT(side(d.point[j]) * s_e, 0) << "element " << e << " node " << k;
        EXPECT_LE(std::abs(side(d.point[j])), basis::kInset * 0.25 * (1 + 1e-9));
      } else {
        EXPECT_EQ(d.point[j], d.position[j]);  // shared, continuous: no inset
      }
    }
  }
}

TEST(QuadraticDofs, DegreeZeroCurveSplitsMidpointsOnIt) { check_curve(0); }
TEST(QuadraticDofs, DegreeOneCurveKeepsContinuity) { check_curve(1); }
TEST(QuadraticDofs, DegreeTwoCurveKeepsContinuity) { check_curve(2); }

// The shape functions from their definition: Kronecker at the six nodes,
// a partition of unity, and integrals 0 (corners) and a third of the area
// (midpoints) by an independent rule.
TEST(QuadraticShape, NodalPartitionOfUnityAndIntegrals) {
  const std::array<std::array<double, 3>, 6> nodes{
      {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.5, 0.5, 0}, {0, 0.5, 0.5}, {0.5, 0, 0.5}}};
  for (int i = 0; i < 6; ++i) {
    auto phi = basis::quadratic_shape(nodes[i]);
    // Products of 0, 0.5, 1 and 2: exact in binary.
    for (int k = 0; k < 6; ++k) EXPECT_EQ(phi[k], i == k ? 1.0 : 0.0) << i << " " << k;
  }
  // The integrals over the reference triangle by the centroid rule on a
  // 200 x 200 subdivision: exact for the linear part, O(h^2) for the
  // quadratic one (2e-6 of the area at h = 1/200).
  const int levels = 200;
  std::array<double, 6> integral{};
  double total = 0;
  for (int i = 0; i < levels; ++i)
    for (int j = 0; i + j < levels; ++j)
      for (int up = 0; up < 2; ++up) {
        if (up && i + j + 1 >= levels) continue;
        double u = (i + (up ? 2.0 : 1.0) / 3) / levels, v = (j + (up ? 2.0 : 1.0) / 3) / levels;
        auto phi = basis::quadratic_shape({1 - u - v, u, v});
        double sum = 0;
        for (int k = 0; k < 6; ++k) {
          integral[k] += phi[k];
          sum += phi[k];
        }
        EXPECT_NEAR(sum, 1.0, 1e-15);  // rounding of a six-term sum
        total += 1;
      }
  for (int k = 0; k < 6; ++k)
    EXPECT_NEAR(integral[k] / total, k < 3 ? 0.0 : 1.0 / 3, 1e-5) << "node " << k;
}

// A quadratic given by its values at the DOFs' nodes is reproduced
// everywhere (P2 interpolation is exact on quadratics).
TEST(QuadraticShape, EvaluateReproducesQuadratics) {
  auto s = test::unit_square();
  auto m = mesh::discontinuity_mesh(s, {test::segment(s, {0.5, 0, 0}, {0.5, 1, 0}, 1)}, 0.3);
  auto d = basis::quadratic_dofs(m);
  auto q = [](const Vec3& p) {
    return 1 + 2 * p.x - p.y + 3 * p.x * p.x - 4 * p.x * p.y + p.y * p.y;
  };
  std::vector<Rgb> values;
  for (int j = 0; j < d.count(); ++j) values.push_back(Rgb::all(q(d.position[j])));
  basis::Locator locate(m, 1);
  Rng rng(4);
  for (int k = 0; k < 500; ++k) {
    Vec3 p{rng.uniform(), rng.uniform(), 0};
    auto at = locate.locate(0, s.faces[0].frame.to_local(p));
    Rgb b = basis::evaluate(basis::Kind::kQuadratic, d, {}, values, at);
    // Rounding of the barycentrics and a six-term blend of values below 8.
    EXPECT_NEAR(b[0], q(p), 1e-12) << p.x << "," << p.y;
  }
}

// With arbitrary DOF values, b is continuous across every edge whose DOFs
// are shared (ordinary edges and the degree-1 curve here) and may jump only
// across degree-0 edges: the two elements of an edge agree at points on it.
TEST(QuadraticShape, ContinuousExceptAcrossDegreeZeroCurves) {
  auto s = test::unit_square();
  auto m = mesh::discontinuity_mesh(s,
                                    {test::segment(s, {0.5, 0, 0}, {0.5, 1, 0}, 0),
                                     test::segment(s, {0, 0.5, 0}, {1, 0.5, 0}, 1)},
                                    0.25);
  auto d = basis::quadratic_dofs(m);
  Rng rng(8);
  std::vector<Rgb> values;
  for (int j = 0; j < d.count(); ++j) values.push_back(Rgb::all(rng.uniform()));
  // b at the point (1 - t) v_a + t v_b of an edge, seen from element e.
  auto on_edge = [&](int e, int a, int b, double t) {
    basis::Location at;
    at.element = e;
    for (int k = 0; k < 3; ++k) {
      int v = m.elements[e].v[k];
      at.barycentric[k] = v == a ? 1 - t : v == b ? t : 0.0;
    }
    return basis::evaluate(basis::Kind::kQuadratic, d, {}, values, at)[0];
  };
  std::map<std::pair<int, int>, std::vector<int>> elements_of;
  for (std::size_t e = 0; e < m.elements.size(); ++e)
    for (int k = 0; k < 3; ++k) {
      int a = m.elements[e].v[k], b = m.elements[e].v[(k + 1) % 3];
      elements_of[{std::min(a, b), std::max(a, b)}].push_back(int(e));
    }
  int shared = 0, jumps = 0;
  double largest_jump = 0;
  for (const auto& [edge, els] : elements_of) {
    if (els.size() != 2) continue;
    const bool jump =
        m.vertices[edge.first].position.x == 0.5 && m.vertices[edge.second].position.x == 0.5;
    for (double t : {0.25, 0.5, 0.8}) {
      double b1 = on_edge(els[0], edge.first, edge.second, t);
      double b2 = on_edge(els[1], edge.first, edge.second, t);
      if (jump) {
        largest_jump = std::max(largest_jump, std::abs(b1 - b2));
      } else {
        // The same three DOF values (below 1) blended with the same weights
        // (the shape functions of the third node vanish on the edge), maybe
        // summed in another order: rounding only.
        EXPECT_NEAR(b1, b2, 1e-14) << "edge " << edge.first << "-" << edge.second << " t " << t;
      }
    }
    (jump ? jumps : shared)++;
  }
  EXPECT_GE(jumps, 4);
  EXPECT_GT(shared, 50);
  EXPECT_GT(largest_jump, 0.1) << "independent values on the two sides of the degree-0 curve";
}

}  // namespace
}  // namespace penumbra
