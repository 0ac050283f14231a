// Tests of the uniform mesher: coverage (areas), size and shape bounds,
// orientation, conformity between faces of one object (shared edges and
// T-junctions), determinism.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "mesh/mesh.h"
#include "scene/scene.h"
#include "support/scenes.h"
#include "util/error.h"
#include "util/rng.h"

namespace penumbra::mesh {
namespace {

using scene::Face;
using scene::Scene;

// A fixed rigid motion in general position, so that face frames are not
// axis-aligned and world-to-local rounding is exercised.
struct Motion {
  Vec3 r0, r1, r2, shift;
  Vec3 operator()(const Vec3& p) const { return Vec3(dot(r0, p), dot(r1, p), dot(r2, p)) + shift; }
};
Motion fixed_motion(std::uint64_t seed) {
  Rng rng(seed);
  const double a = 2 * kPi * rng.uniform(), b = 2 * kPi * rng.uniform(),
               c = 2 * kPi * rng.uniform();
  // Rz(a) Ry(b) Rx(c)
  const double ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b),
               cc = std::cos(c), sc = std::sin(c);
  return {Vec3(ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc),
          Vec3(sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc),
          Vec3(-sb, cb * sc, cb * cc), Vec3(3.25, -2.5, 5.125)};
}
std::vector<Vec3> moved(const std::vector<Vec3>& poly, const Motion& m) {
  std::vector<Vec3> out;
  for (const Vec3& p : poly) out.push_back(m(p));
  return out;
}

const std::vector<Vec3> kSquare{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
const std::vector<Vec3> kLHexagon{{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}, {1, 2, 0}, {0, 2, 0}};
const std::vector<Vec3> kTriangle{{0, 0, 0}, {1, 0, 0}, {0.4, 0.9, 0}};

// The unit cube's six faces, counter-clockwise seen from outside.
std::vector<std::vector<Vec3>> cube_faces() {
  return {{{0, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, 0, 0}},   // z = 0
          {{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}},   // z = 1
          {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}},   // y = 0
          {{0, 1, 0}, {0, 1, 1}, {1, 1, 1}, {1, 1, 0}},   // y = 1
          {{0, 0, 0}, {0, 0, 1}, {0, 1, 1}, {0, 1, 0}},   // x = 0
          {{1, 0, 0}, {1, 1, 0}, {1, 1, 1}, {1, 0, 1}}};  // x = 1
}

double world_edge(const Mesh& m, const Element& e, int k) {
  return length(m.vertices[e.v[(k + 1) % 3]].position - m.vertices[e.v[k]].position);
}

double distance_to_segment3(const Vec3& p, const Vec3& a, const Vec3& b) {
  const double t = std::clamp(dot(p - a, b - a) / length_squared(b - a), 0.0, 1.0);
  return length(p - (a + (b - a) * t));
}

using EdgeKey = std::array<double, 6>;
EdgeKey edge_key(Vec3 a, Vec3 b) {
  if (std::make_tuple(b.x, b.y, b.z) < std::make_tuple(a.x, a.y, a.z)) std::swap(a, b);
  return {a.x, a.y, a.z, b.x, b.y, b.z};
}

// Conformity oracle: for faces f != g of one object, every boundary element
// edge of f whose two end points lie on one edge of g is also a boundary
// element edge of g, with end points equal to the bit. Returns the number of
// such edges checked. "Lies on" within 1e-9 of the scene diameter: the
// mesher's own tolerance; the points compared must then be identical.
int check_conformity(const Scene& s, const Mesh& m) {
  const double tol = 1e-9 * s.diameter();
  std::vector<std::set<EdgeKey>> boundary(s.faces.size());
  for (const Element& e : m.elements)
    for (int k = 0; k < 3; ++k)
      if (e.edge_degree[k] == kBoundary)
        boundary[e.face].insert(
            edge_key(m.vertices[e.v[k]].position, m.vertices[e.v[(k + 1) % 3]].position));
  int checked = 0;
  for (std::size_t f = 0; f < s.faces.size(); ++f)
    for (std::size_t g = 0; g < s.faces.size(); ++g) {
      if (f == g || s.faces[f].object != s.faces[g].object) continue;
      const auto& gv = s.faces[g].vertices;
      for (const EdgeKey& e : boundary[f]) {
        const Vec3 a(e[0], e[1], e[2]), b(e[3], e[4], e[5]);
        for (std::size_t j = 0; j < gv.size(); ++j) {
          const Vec3 &c = gv[j], &d = gv[(j + 1) % gv.size()];
          if (distance_to_segment3(a, c, d) <= tol && distance_to_segment3(b, c, d) <= tol) {
            ++checked;
            EXPECT_TRUE(boundary[g].count(e))
                << "face " << f << " edge " << a << "-" << b << " is not an edge of face " << g;
          }
        }
      }
    }
  return checked;
}

// Bounds every test checks.
void check_bounds(const Scene& s, const Mesh& m, double max_edge) {
  ASSERT_EQ(m.face_elements.size(), s.faces.size());
  for (std::size_t f = 0; f < s.faces.size(); ++f) {
    double area = 0;
    for (int i : m.face_elements[f]) area += m.elements[i].area;
    // Element areas come from rounded coordinates: the sum of N of them is off
    // by about N * 1e-16 relative (N < 1e5 here); one triangle too many or too
    // few would change it by far more than 1e-9.
    EXPECT_NEAR(area, s.faces[f].area, 1e-9 * s.faces[f].area) << "face " << f;
  }
  for (const Element& e : m.elements) {
    for (int k = 0; k < 3; ++k)
      // CGAL's bound holds exactly on the squared local lengths in doubles;
      // world positions add to_world's rounding, about 1e-16 of the
      // coordinates' size, far below 1e-12 of the element size here.
      EXPECT_LE(world_edge(m, e, k), max_edge * (1 + 1e-12));
    const Vec3 p0 = m.vertices[e.v[0]].position, p1 = m.vertices[e.v[1]].position,
               p2 = m.vertices[e.v[2]].position;
    // Elements lie in their face's plane, so the unit normals agree up to
    // rounding of the element's coordinates (~1e-14 here).
    EXPECT_GT(dot(normalize(cross(p1 - p0, p2 - p0)), s.faces[e.face].normal), 1 - 1e-9);
  }
}

TEST(UniformMesh, AreasSizesAndNormalsOnSquareLAndTriangle) {
  const Motion motion = fixed_motion(7);
  for (const auto& poly : {kSquare, kLHexagon, kTriangle}) {
    for (bool move : {false, true}) {
      const Scene s = test::scene_of_polygons({move ? moved(poly, motion) : poly}, {0});
      for (double max_edge : {0.5, 0.13, 1.0 / 32}) {
        const Mesh m = uniform_mesh(s, max_edge);
        SCOPED_TRACE(testing::Message()
                     << poly.size() << " corners, moved " << move << ", max_edge " << max_edge);
        check_bounds(s, m, max_edge);
        EXPECT_FALSE(m.elements.empty());
      }
    }
  }
}

TEST(UniformMesh, MinimumAngleOnSquare) {
  for (double max_edge : {0.3, 0.1, 1.0 / 64}) {
    const Scene s = test::scene_of_polygons({moved(kSquare, fixed_motion(11))}, {0});
    const Mesh m = uniform_mesh(s, max_edge);
    std::printf("square, max_edge %g: %zu elements, min angle %.3f degrees\n", max_edge,
                m.elements.size(), m.min_angle_degrees);
    // CGAL compares squared sines in doubles; angles recomputed from world
    // coordinates differ by rounding, far below 1e-9 degrees.
    EXPECT_GE(m.min_angle_degrees, 20 - 1e-9);
  }
}

TEST(UniformMesh, VerticesBelongToTheirFaceAndElementsListed) {
  const Scene s = test::scene_of_polygons(cube_faces(), {0, 0, 0, 0, 0, 0});
  const Mesh m = uniform_mesh(s, 0.3);
  std::size_t listed = 0;
  for (std::size_t f = 0; f < s.faces.size(); ++f) {
    listed += m.face_elements[f].size();
    for (int i : m.face_elements[f]) EXPECT_EQ(m.elements[i].face, int(f));
    for (int i : m.face_vertices[f]) {
      EXPECT_EQ(m.vertices[i].face, int(f));
      // On the face's plane; local coordinates map to the position (1e-12:
      // rounding of a unit-size frame).
      EXPECT_NEAR(s.faces[f].frame.height(m.vertices[i].position), 0, 1e-12);
      EXPECT_LE(length(s.faces[f].frame.to_world(m.vertices[i].local) - m.vertices[i].position),
                1e-12);
    }
  }
  EXPECT_EQ(listed, m.elements.size());
}

TEST(UniformMesh, CubeFacesConformAlongSharedEdges) {
  for (bool move : {false, true}) {
    std::vector<std::vector<Vec3>> faces = cube_faces();
    if (move)
      for (auto& f : faces) f = moved(f, fixed_motion(3));
    const Scene s = test::scene_of_polygons(faces, {0, 0, 0, 0, 0, 0});
    for (double max_edge : {0.3, 0.25, 0.11, 1.0 / 40}) {
      SCOPED_TRACE(testing::Message() << "moved " << move << ", max_edge " << max_edge);
      const Mesh m = uniform_mesh(s, max_edge);
      check_bounds(s, m, max_edge);
      // Each of the 12 cube edges carries at least ceil(1 / max_edge) element
      // edges in each of its two faces, checked from both sides.
      EXPECT_GE(check_conformity(s, m), 12 * 2 * int(std::ceil(1 / max_edge)));
    }
  }
}

TEST(UniformMesh, TJunctionBigFaceMatchesTwoSmallFaces) {
  // A 2 x 1 floor whose front edge (y = 0) is shared by two walls hanging
  // below it, 0.7 and 1.3 wide: the floor's edge must be cut at x = 0.7 and
  // split as each wall's edge is.
  const Motion motion = fixed_motion(5);
  for (bool move : {false, true}) {
    auto mv = [&](std::vector<Vec3> p) { return move ? moved(p, motion) : p; };
    const Scene s = test::scene_of_polygons({mv({{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {0, 1, 0}}),
                                mv({{0, 0, 0}, {0, 0, -1}, {0.7, 0, -1}, {0.7, 0, 0}}),
                                mv({{0.7, 0, 0}, {0.7, 0, -1}, {2, 0, -1}, {2, 0, 0}})},
                               {0, 0, 0});
    for (double max_edge : {0.3, 0.4, 0.07}) {
      SCOPED_TRACE(testing::Message() << "moved " << move << ", max_edge " << max_edge);
      const Mesh m = uniform_mesh(s, max_edge);
      check_bounds(s, m, max_edge);
      EXPECT_GE(check_conformity(s, m),
                2 * (int(std::ceil(0.7 / max_edge)) + int(std::ceil(1.3 / max_edge))));
      // The T-junction point is a vertex of the floor's mesh.
      bool found = false;
      for (int i : m.face_vertices[0]) found |= m.vertices[i].position == s.faces[1].vertices[3];
      EXPECT_TRUE(found);
    }
  }
}

TEST(UniformMesh, LPrismConforms) {
  // An extruded L (2 caps, 6 walls, rotated): a non-convex cap whose edges
  // meet walls of different lengths; refinement near the reflex corner
  // splits boundary edges, which exercises the conformity rounds.
  const Motion motion = fixed_motion(9);
  std::vector<std::vector<Vec3>> faces;
  std::vector<Vec3> bottom, top;
  for (const Vec3& p : kLHexagon) {
    bottom.push_back(p);
    top.push_back(p + Vec3(0, 0, 0.6));
  }
  faces.push_back(std::vector<Vec3>(bottom.rbegin(), bottom.rend()));  // facing -z
  faces.push_back(top);
  for (std::size_t k = 0; k < bottom.size(); ++k) {
    const std::size_t j = (k + 1) % bottom.size();
    faces.push_back({bottom[k], bottom[j], top[j], top[k]});
  }
  for (auto& f : faces) f = moved(f, motion);
  const Scene s = test::scene_of_polygons(faces, std::vector<int>(faces.size(), 0));
  for (double max_edge : {0.35, 0.2, 0.09, 0.031}) {
    SCOPED_TRACE(testing::Message() << "max_edge " << max_edge);
    const Mesh m = uniform_mesh(s, max_edge);
    check_bounds(s, m, max_edge);
    EXPECT_GT(check_conformity(s, m), 0);
  }
}

TEST(UniformMesh, ThinConeConforms) {
  // A 24-sided cone: side triangles with 4.3-degree apex angles, where no
  // refinement reaches 20 degrees. Ruppert's cluster splits at the apex,
  // shared between faces, never settle (uniform_mesher.cpp, step 4): the
  // faces are meshed at last without boundary splitting.
  const Motion motion = fixed_motion(13);
  const int sides = 24;
  std::vector<Vec3> ring;
  for (int k = 0; k < sides; ++k)
    ring.push_back(
        Vec3(0.3 * std::cos(2 * kPi * k / sides), 0.3 * std::sin(2 * kPi * k / sides), 0));
  std::vector<std::vector<Vec3>> faces{std::vector<Vec3>(ring.rbegin(), ring.rend())};
  for (int k = 0; k < sides; ++k) faces.push_back({ring[k], ring[(k + 1) % sides], Vec3(0, 0, 1)});
  for (auto& f : faces) f = moved(f, motion);
  const Scene s = test::scene_of_polygons(faces, std::vector<int>(faces.size(), 0));
  for (double max_edge : {0.2, 0.1, 0.043, 0.02}) {
    SCOPED_TRACE(testing::Message() << "max_edge " << max_edge);
    UniformMeshStats stats;
    const Mesh m = uniform_mesh(s, max_edge, &stats);
    std::printf(
        "cone, max_edge %g: %zu elements, %d rounds, %zu shared points, %zu faces kept "
        "their boundary, min angle %.2f\n",
        max_edge, m.elements.size(), stats.rounds, stats.shared_points,
        stats.faces_with_boundary_kept, m.min_angle_degrees);
    check_bounds(s, m, max_edge);
    EXPECT_GE(check_conformity(s, m), 2 * sides * 2);
    EXPECT_GT(stats.faces_with_boundary_kept, 0u);  // step 4 ended the rounds
  }
}

// Sliver triangles (0.8 m long, 1e-4 to 1e-8 m high) sharing their long
// side with a square of the same object. CGAL's refinement crowded points
// into the sharp tips without end (1e-4: 14,836 elements in 41 s; 1e-5: out
// of memory; 2.7e-9 in the Cornell box: a crash inside CGAL); a face with a
// corner under 1 degree is meshed by refine_outside_thin_parts instead,
// which refines the tips for size only. Measured: 5 or 6 elements on the
// sliver at max-edge 0.3, for every height. Pinned: at most 12 (twice the
// 0.8 / 0.3 pieces its long sides need, and the tip), the bounds of every
// mesh, and conformity with the square.
TEST(UniformMesh, SliverTrianglesGetAFewElementsNotABlowUp) {
  const Motion motion = fixed_motion(17);
  // (Not thinner: the conformity oracle calls a point "on" the shared edge
  // within 1e-9 of the scene's size, and the sliver's other sides come
  // that close to it.)
  for (double h : {1e-4, 1e-6, 1e-8}) {
    SCOPED_TRACE(testing::Message() << "height " << h);
    const std::vector<Vec3> sliver{Vec3(-0.4, 0, 0), Vec3(0.4, 0, 0), Vec3(0, h, 0)};
    const std::vector<Vec3> square{Vec3(-0.4, -0.8, 0), Vec3(0.4, -0.8, 0), Vec3(0.4, 0, 0),
                                   Vec3(-0.4, 0, 0)};
    const Scene s = test::scene_of_polygons({moved(square, motion), moved(sliver, motion)}, {0, 0});
    const double max_edge = 0.3;
    const Mesh m = uniform_mesh(s, max_edge);
    EXPECT_LE(m.face_elements[1].size(), 12u);
    std::printf("sliver %g m high: %zu elements on it, %zu in all\n", h, m.face_elements[1].size(),
                m.elements.size());
    double area = 0;
    for (int i : m.face_elements[1]) area += m.elements[std::size_t(i)].area;
    // The sliver's elements' areas come from world coordinates rounded to
    // about 1e-16 of their size (~5 m after the motion): over an area of
    // 0.4 h that is a relative error of about 1e-15 / h, 1e-7 at h = 1e-8.
    EXPECT_NEAR(area, s.faces[1].area, 1e-5 * s.faces[1].area);
    for (const Element& e : m.elements)
      for (int k = 0; k < 3; ++k) EXPECT_LE(world_edge(m, e, k), max_edge * (1 + 1e-12));
    EXPECT_GE(check_conformity(s, m), 2);
  }
}

// The Cornell box with an 18th face, a triangle 0.384 m long and 2.7e-9 m
// high (tests/data/scenes/cornell_sliver.json): CGAL's refinement crashed
// on it at this max-edge. Measured: 6 elements on the sliver.
TEST(UniformMesh, CornellBoxWithASliverMeshes) {
  const Scene s =
      scene::load_scene(std::string(PENUMBRA_SOURCE_DIR) + "/tests/data/scenes/cornell_sliver.json");
  const double max_edge = 0.16012339686074056;
  const Mesh m = uniform_mesh(s, max_edge);
  const std::size_t sliver = s.faces.size() - 1;
  EXPECT_LE(m.face_elements[sliver].size(), 12u);
  for (std::size_t f = 0; f < s.faces.size(); ++f) {
    double area = 0;
    for (int i : m.face_elements[f]) area += m.elements[std::size_t(i)].area;
    // On the sliver (7.4e-13 m^2) rounding of the corners (1e-16 of 0.5 m)
    // times its length (0.384 m), for each of a few elements, is about
    // 1e-16 m^2: allowed 1e-15 m^2. Elsewhere as in check_bounds.
    EXPECT_NEAR(area, s.faces[f].area, f == sliver ? 1e-15 : 1e-9 * s.faces[f].area) << "face " << f;
  }
  for (const Element& e : m.elements)
    for (int k = 0; k < 3; ++k) EXPECT_LE(world_edge(m, e, k), max_edge * (1 + 1e-12));
}

TEST(UniformMesh, RandomStarPolygonsMeetBounds) {
  // Random star-shaped polygons (3 to 14 corners, non-convex, some sharp
  // corners) at random sizes, seed fixed. In 3,000 such trials 4 faces missed
  // max_edge when meshed without boundary splitting, before the fix in
  // KeepConstrainedEdges (cdt_test.cpp); with Ruppert's splitting none did.
  Rng rng(1);
  for (int t = 0; t < 400; ++t) {
    const int n = 3 + int(rng.uniform() * 12);
    std::vector<Vec3> poly;
    for (int k = 0; k < n; ++k) {
      const double a = 2 * kPi * (k + 0.8 * rng.uniform()) / n, r = 0.1 + rng.uniform();
      poly.push_back(Vec3(r * std::cos(a), r * std::sin(a), 0));
    }
    const Scene s = test::scene_of_polygons({poly}, {0});
    const double max_edge = 0.02 + 0.5 * rng.uniform();
    SCOPED_TRACE(testing::Message() << "trial " << t);
    check_bounds(s, uniform_mesh(s, max_edge), max_edge);
  }
}

// An extruded polygon: caps facing -z and +z, walls between them.
std::vector<std::vector<Vec3>> prism(const std::vector<Vec3>& base, double height) {
  std::vector<std::vector<Vec3>> faces{std::vector<Vec3>(base.rbegin(), base.rend())};
  std::vector<Vec3> top;
  for (const Vec3& p : base) top.push_back(p + Vec3(0, 0, height));
  faces.push_back(top);
  for (std::size_t k = 0; k < base.size(); ++k) {
    const std::size_t j = (k + 1) % base.size();
    faces.push_back({base[k], base[j], top[j], top[k]});
  }
  return faces;
}

TEST(UniformMesh, CombPrismConformsAfterRounds) {
  // A comb: teeth and gaps narrower than max_edge, so Ruppert's refinement
  // splits cap and wall edges for angle, and the rounds must make the faces
  // agree.
  std::vector<Vec3> comb{{0, 0, 0}, {1, 0, 0}};
  const std::vector<double> teeth{0.13, 0.05, 0.21, 0.08, 0.1}, gaps{0.04, 0.12, 0.03, 0.24};
  const std::vector<double> tops{0.9, 0.55, 1.2, 0.7, 1.0};
  double x = 1;
  for (std::size_t k = 0; k < teeth.size(); ++k) {
    comb.push_back({x, tops[k], 0});
    x = k + 1 < teeth.size() ? x - teeth[k] : 0;
    comb.push_back({x, tops[k], 0});
    if (k < gaps.size()) {
      comb.push_back({x, 0.2, 0});
      x -= gaps[k];
      comb.push_back({x, 0.2, 0});
    }
  }
  std::vector<std::vector<Vec3>> faces = prism(comb, 0.35);
  for (auto& f : faces) f = moved(f, fixed_motion(17));
  const Scene s = test::scene_of_polygons(faces, std::vector<int>(faces.size(), 0));
  int most_rounds = 0;
  for (double max_edge : {0.3, 0.15, 0.07, 0.03}) {
    SCOPED_TRACE(testing::Message() << "max_edge " << max_edge);
    UniformMeshStats stats;
    const Mesh m = uniform_mesh(s, max_edge, &stats);
    std::printf(
        "comb prism, max_edge %g: %zu elements, %d rounds, %zu shared points, %zu faces kept "
        "their boundary, min angle %.2f\n",
        max_edge, m.elements.size(), stats.rounds, stats.shared_points,
        stats.faces_with_boundary_kept, m.min_angle_degrees);
    check_bounds(s, m, max_edge);
    EXPECT_GT(check_conformity(s, m), 0);
    most_rounds = std::max(most_rounds, stats.rounds);
  }
  EXPECT_GT(most_rounds, 1);  // the boundary splits were shared (step 3)
}

TEST(UniformMesh, DifferentObjectsNeedNotConformButStillMesh) {
  // Two faces of different objects sharing an edge are meshed independently.
  const Scene s = test::scene_of_polygons(
      {{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}}},
      {0, 1});
  const Mesh m = uniform_mesh(s, 0.3);
  check_bounds(s, m, 0.3);
}

// The same mesh to the bit: vertices (world and frame positions, faces)
// and elements (corners, edge degrees), in the same order.
void expect_same_mesh(const Mesh& a, const Mesh& b) {
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_EQ(a.elements.size(), b.elements.size());
  for (std::size_t i = 0; i < a.vertices.size(); ++i) {
    EXPECT_EQ(a.vertices[i].position, b.vertices[i].position);
    EXPECT_EQ(a.vertices[i].local, b.vertices[i].local);
    EXPECT_EQ(a.vertices[i].face, b.vertices[i].face);
  }
  for (std::size_t i = 0; i < a.elements.size(); ++i) {
    EXPECT_EQ(a.elements[i].v, b.elements[i].v);
    EXPECT_EQ(a.elements[i].edge_degree, b.elements[i].edge_degree);
  }
}

// A moved cube (one object) and a moved L hexagon (another).
Scene moved_cube_and_hexagon() {
  std::vector<std::vector<Vec3>> faces = cube_faces();
  for (auto& f : faces) f = moved(f, fixed_motion(3));
  faces.push_back(moved(kLHexagon, fixed_motion(4)));
  return test::scene_of_polygons(faces, {0, 0, 0, 0, 0, 0, 1});
}

TEST(UniformMesh, DeterministicAndIndependentOfThreadCount) {
  const Scene s = moved_cube_and_hexagon();
  const Mesh a = uniform_mesh(s, 0.07);
  Mesh b;
  {
    tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
    b = uniform_mesh(s, 0.07);
  }
  const Mesh c = uniform_mesh(s, 0.07);
  expect_same_mesh(a, b);
  expect_same_mesh(a, c);
}

// A size field that is the mesher's max_edge everywhere takes the graded
// criteria's own path (polygon_cdt.cpp, Criteria::Is_bad) and must give
// CGAL's uniform mesh to the bit: the same vertices and triangles.
// Constraint segments (two passes give the contact segments): each lies on
// element edges marked degree 0, whole (the unique such edges along it add
// up to its length, 1e-9: rounding of coordinates of order 1), including
// ends that differ by rounding (a footprint's corners computed from two
// sides, 1e-17 apart: such a pair made CGAL's refinement crash) and an end
// on the edge the floor shares with the wall, which must then be a vertex
// of the wall's mesh too (the meshes still conform).
TEST(UniformMesh, ConstraintSegmentsLieOnElementEdgesAndTheMeshesStillConform) {
  const Scene s = test::floor_and_wall();
  const scene::Face& floor = s.faces[0];
  auto seg = [&](Vec3 a, Vec3 b) {
    discontinuity::CriticalSegment c;
    c.face = 0;
    c.kind = discontinuity::CurveKind::kContact;
    c.degree = 0;
    c.a = floor.frame.to_local(a);
    c.b = floor.frame.to_local(b);
    return c;
  };
  const double r = 1e-17;  // rounding-sized offsets of repeated corners
  const std::vector<discontinuity::CriticalSegment> constraints{
      seg({0.3, 0.4, 0}, {0.6, 0.4, 0}), seg({0.6 + r, 0.4, 0}, {0.6, 0.45, 0}),
      seg({0.6, 0.45 + r, 0}, {0.3, 0.45, 0}), seg({0.3, 0.45, 0}, {0.3 + r, 0.4 + r, 0}),
      seg({0, 0.7, 0}, {0.2, 0.7, 0})};
  const double max_edge = 0.25;
  const Mesh m = uniform_mesh(s, max_edge, nullptr, SizeField{}, constraints);
  check_bounds(s, m, max_edge);
  EXPECT_GE(check_conformity(s, m), 2 * int(std::ceil(1 / max_edge)));
  std::set<std::pair<int, int>> marked;
  for (const mesh::Element& e : m.elements)
    for (int k = 0; k < 3; ++k)
      if (e.edge_degree[std::size_t(k)] == 0)
        marked.insert(std::minmax(e.v[std::size_t(k)], e.v[std::size_t((k + 1) % 3)]));
  for (const auto& c : constraints) {
    const Vec3 a = floor.frame.to_world(c.a), b = floor.frame.to_world(c.b);
    double covered = 0;
    for (const auto& [i, j] : marked) {
      const Vec3 p = m.vertices[std::size_t(i)].position, q = m.vertices[std::size_t(j)].position;
      auto on = [&](const Vec3& x) {
        const double t = dot(x - a, b - a) / length_squared(b - a);
        return t > -1e-9 && t < 1 + 1e-9 && length(a + (b - a) * t - x) < 1e-9;
      };
      if (m.vertices[std::size_t(i)].face == 0 && on(p) && on(q)) covered += length(q - p);
    }
    EXPECT_NEAR(covered, length(b - a), 1e-9) << "segment from " << a << " to " << b;
  }
  bool on_wall = false;
  for (const mesh::Vertex& v : m.vertices)
    on_wall = on_wall || (v.face == 1 && length(v.position - Vec3{0, 0.7, 0}) < 1e-12);
  EXPECT_TRUE(on_wall) << "the end on the shared edge is no vertex of the wall's mesh";
}

TEST(GradedMesh, AFieldOfMaxEdgeEverywhereGivesTheUniformMesh) {
  const Scene s = moved_cube_and_hexagon();
  const Mesh a = uniform_mesh(s, 0.07);
  const Mesh b = uniform_mesh(s, 0.07, nullptr, [](int, const Vec3&) { return 0.07; });
  expect_same_mesh(a, b);
}

// Elements graded towards a point: every element's longest edge is at most
// the field at its centroid (the criterion CGAL refines by; 1e-12 for the
// world positions' rounding, as check_bounds), and the faces are covered.
TEST(GradedMesh, EveryElementMeetsTheFieldAtItsCentroid) {
  const Motion motion = fixed_motion(11);
  const Scene s = test::scene_of_polygons({moved(kSquare, motion), moved(kLHexagon, fixed_motion(12))}, {-1, -1});
  const Vec3 c = motion({0.3, 0.6, 0});
  const SizeField field = [&](int face, const Vec3& x) {
    return face == 0 ? 0.01 + 0.3 * length(x - c) : 0.25;
  };
  const Mesh m = uniform_mesh(s, 0.25, nullptr, field);
  check_bounds(s, m, 0.25);
  int near = 0;
  for (const Element& e : m.elements) {
    double longest = 0;
    for (int k = 0; k < 3; ++k) longest = std::max(longest, world_edge(m, e, k));
    EXPECT_LE(longest, field(e.face, e.centroid) * (1 + 1e-12)) << "element at " << e.centroid;
    near += e.face == 0 && length(e.centroid - c) < 0.05;
  }
  // A uniform 0.25 mesh has at most a few elements within 5 cm of c; the
  // field asks for edges of 1 to 2.5 cm there.
  EXPECT_GT(near, 20);
}

// proximity_size against closed forms: a floor (z = 0, up) of 2 x 2 m and a
// box hovering over it, [0.5, 1] x [0.5, 1] x [0.1, 0.3], faces outward.
TEST(ProximitySize, RatioTimesTheDistanceToTheNearestFaceInFront) {
  Scene s;
  const int grey = test::add_material(s, "grey", Rgb::all(0.5));
  const int floor = test::add_rect_z(s, 0, 2, 0, 2, 0, true, grey, 0);
  const int first_box_face = int(s.faces.size());
  test::add_box(s, {0.5, 0.5, 0.1}, {1, 1, 0.3}, false, grey, 1);
  const SizeField size = proximity_size(s, 2.0, 2.0, 0.05);
  // Under the box: its bottom 0.1 m above.
  EXPECT_NEAR(size(floor, {0.75, 0.75, 0}), 0.2, 1e-12);
  // Beside it: the bottom's edge at x = 1, z = 0.1, 0.5 m across.
  EXPECT_NEAR(size(floor, {1.5, 0.75, 0}), 2 * std::sqrt(0.25 + 0.01), 1e-12);
  // Farther than largest / ratio from everything in front: largest.
  EXPECT_EQ(size(floor, {1.9, 1.9, 0}), 2.0);
  // The box's bottom (facing down) sees the floor 0.1 m away; its top sees
  // nothing in front: its own sides and the floor lie behind its plane.
  int bottom = -1, top = -1;
  for (int f = first_box_face; f < int(s.faces.size()); ++f) {
    if (s.faces[std::size_t(f)].normal.z < -0.5) bottom = f;
    if (s.faces[std::size_t(f)].normal.z > 0.5) top = f;
  }
  ASSERT_GE(bottom, 0);
  ASSERT_GE(top, 0);
  EXPECT_NEAR(size(bottom, {0.75, 0.75, 0.1}), 0.2, 1e-12);
  EXPECT_EQ(size(top, {0.75, 0.75, 0.3}), 2.0);
  // Nearer than smallest / ratio: smallest.
  Scene low = s;
  test::add_rect_z(low, 0.2, 0.3, 0.2, 0.3, 0.01, false, grey, 2);
  EXPECT_EQ(proximity_size(low, 2.0, 2.0, 0.05)(floor, {0.25, 0.25, 0}), 0.05);
}

TEST(UniformMesh, BoundaryEdgesMarked) {
  const Scene s = test::scene_of_polygons({kLHexagon}, {0});
  const Mesh m = uniform_mesh(s, 0.2);
  double boundary_length = 0;
  for (const Element& e : m.elements)
    for (int k = 0; k < 3; ++k)
      if (e.edge_degree[k] == kBoundary)
        boundary_length += world_edge(m, e, k);
      else
        EXPECT_EQ(e.edge_degree[k], kNoCurve);
  // Perimeter of the L is 8; 1e-12: rounding of a sum of ~40 lengths.
  EXPECT_NEAR(boundary_length, 8, 1e-12);
}

TEST(UniformMesh, DefaultMaxEdgeIsDiagonalOver16) {
  const Scene s = test::scene_of_polygons(cube_faces(), {0, 0, 0, 0, 0, 0});
  EXPECT_DOUBLE_EQ(default_max_edge(s), std::sqrt(3.0) / 16);
}

TEST(UniformMesh, RejectsNonPositiveMaxEdge) {
  const Scene s = test::scene_of_polygons({kSquare}, {0});
  EXPECT_THROW(uniform_mesh(s, 0), InputError);
  EXPECT_THROW(uniform_mesh(s, -1), InputError);
  EXPECT_THROW(uniform_mesh(s, NAN), InputError);
}

TEST(UniformMesh, Timing) {
  // Not a benchmark (bench/ has those): a record of the order of magnitude.
  for (double max_edge : {1.0 / 64, 1.0 / 128}) {
    const Scene square = test::scene_of_polygons({kSquare}, {0});
    const Scene cube = test::scene_of_polygons(cube_faces(), {0, 0, 0, 0, 0, 0});
    for (const Scene* s : {&square, &cube}) {
      const auto t0 = std::chrono::steady_clock::now();
      const Mesh m = uniform_mesh(*s, max_edge);
      const double sec =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("%zu face(s), max_edge 1/%g: %zu elements in %.3f s\n", s->faces.size(),
                  1 / max_edge, m.elements.size(), sec);
    }
  }
}

}  // namespace
}  // namespace penumbra::mesh
