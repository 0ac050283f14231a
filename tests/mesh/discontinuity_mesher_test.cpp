// Tests of the discontinuity mesher (mesh.h, discontinuity_mesher.cpp): the
// mesh covers each face, follows every critical segment with element edges
// of the right degree, and stays free of slivers where segments meet or
// coincide up to rounding. Critical segments are placed by hand here (the
// discontinuity module computes the real ones); degenerate configurations are
// data, in tests/data/mesh/degenerate_cases.txt.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "discontinuity/critical.h"
#include "geometry/polygon.h"
#include "mesh/mesh.h"
#include "support/scenes.h"
#include "util/error.h"
#include "util/rng.h"

namespace penumbra::mesh {
namespace {

using discontinuity::CriticalSegment;
using scene::Face;
using scene::Scene;

std::vector<Vec3> in_plane(const std::vector<Vec2>& poly) {
  std::vector<Vec3> out;
  for (const Vec2& p : poly) out.push_back(Vec3(p.x, p.y, 0));
  return out;
}

// A rotation in general position and a shift, so that frames are not
// axis-aligned and world-to-frame rounding differs from the plain numbers.
std::vector<Vec3> moved(const std::vector<Vec3>& poly, std::uint64_t seed) {
  Rng rng(seed);
  const double a = 2 * kPi * rng.uniform(), b = 2 * kPi * rng.uniform(),
               c = 2 * kPi * rng.uniform();
  const double ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b),
               cc = std::cos(c), sc = std::sin(c);
  const Vec3 r0(ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc),
      r1(sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc), r2(-sb, cb * sc, cb * cc);
  const Vec3 shift(3.25 * rng.uniform(), -2.5, 5.125);
  std::vector<Vec3> out;
  for (const Vec3& p : poly) out.push_back(Vec3(dot(r0, p), dot(r1, p), dot(r2, p)) + shift);
  return out;
}

CriticalSegment segment(int face, Vec2 a, Vec2 b, int degree) {
  CriticalSegment s;
  s.face = face;
  s.a = a;
  s.b = b;
  s.degree = degree;
  return s;
}

const std::vector<Vec2> kSquare{{0, 0}, {1, 0}, {1, 1}, {0, 1}};
const std::vector<Vec2> kLHexagon{{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};

double snap_tolerance(const Face& f) { return kSnapTolerance * polygon_diameter(f.vertices); }

std::array<Vec2, 3> local_corners(const Mesh& m, const Element& e) {
  return {m.vertices[e.v[0]].local, m.vertices[e.v[1]].local, m.vertices[e.v[2]].local};
}

// Smallest altitude of a triangle: twice its area over its longest edge.
double thinness(const std::array<Vec2, 3>& p) {
  const double longest = std::max({length(p[1] - p[0]), length(p[2] - p[1]), length(p[0] - p[2])});
  return std::abs(cross(p[1] - p[0], p[2] - p[0])) / longest;
}

// Element edges of face f on a critical curve: (a, b, degree), frame coordinates.
struct CurveEdge {
  Vec2 a, b;
  int degree;
};
std::vector<CurveEdge> curve_edges(const Mesh& m, int f) {
  std::vector<CurveEdge> out;
  for (int i : m.face_elements[f]) {
    const Element& e = m.elements[i];
    for (int k = 0; k < 3; ++k)
      if (e.edge_degree[k] >= 0)
        out.push_back(
            {m.vertices[e.v[k]].local, m.vertices[e.v[(k + 1) % 3]].local, e.edge_degree[k]});
  }
  return out;
}

// The checks every test makes. Tolerances:
//  - areas: element areas come from rounded world coordinates, and the
//    boundary may bend by rounding where a point was snapped onto it; the sum
//    of N < 1e5 areas is off by about N * 1e-16 relative, while a missing or
//    doubled element would change it by far more than 1e-9.
//  - coverage: a sample of a segment must lie on an element edge of a degree
//    at most the segment's, within 1e-9 of the face diameter (mesh.h's
//    promise): snapping moves a curve by at most the distances it snapped
//    across (at most 1e-12 of the face in these tests, far below the 1e-10
//    snap tolerance) and refinement's Steiner points on it are rounded
//    (1e-16).
//  - slivers (where asked): no element thinner than the snap tolerance.
void check_mesh(const Scene& s, const std::vector<CriticalSegment>& segments, const Mesh& m,
                bool no_slivers = false) {
  ASSERT_EQ(m.face_elements.size(), s.faces.size());
  for (std::size_t f = 0; f < s.faces.size(); ++f) {
    const Face& face = s.faces[f];
    double area = 0;
    for (int i : m.face_elements[f]) area += m.elements[i].area;
    EXPECT_NEAR(area, face.area, 1e-9 * face.area) << "face " << f;
    const double tol = snap_tolerance(face);
    for (int i : m.face_elements[f]) {
      const Element& e = m.elements[i];
      EXPECT_GT(e.area, 0);
      const auto p = local_corners(m, e);
      EXPECT_GT(cross(p[1] - p[0], p[2] - p[0]), 0);  // counter-clockwise in the frame
      if (no_slivers) {
        EXPECT_GE(thinness(p), tol) << "face " << f << " element " << i;
      }
    }
    // Vertices inside the face or on its boundary (to rounding: 1e-12 of a
    // face at most a few metres wide); clipped parts leave none outside.
    for (int i : m.face_vertices[f]) {
      const Vec2 q = m.vertices[i].local;
      EXPECT_TRUE(point_in_polygon(face.local, q) || distance_to_boundary(face.local, q) < 1e-12)
          << "face " << f << " vertex " << q;
    }
  }
  std::map<int, std::vector<CurveEdge>> edges;
  for (const CriticalSegment& c : segments) {
    const Face& face = s.faces[c.face];
    if (!edges.count(c.face)) edges[c.face] = curve_edges(m, c.face);
    const double tol = 1e-9 * polygon_diameter(face.vertices);
    // The curve edges near the segment's bounding box.
    std::vector<CurveEdge> near;
    for (const CurveEdge& e : edges[c.face])
      if (std::max(e.a.x, e.b.x) >= std::min(c.a.x, c.b.x) - tol &&
          std::min(e.a.x, e.b.x) <= std::max(c.a.x, c.b.x) + tol &&
          std::max(e.a.y, e.b.y) >= std::min(c.a.y, c.b.y) - tol &&
          std::min(e.a.y, e.b.y) <= std::max(c.a.y, c.b.y) + tol)
        near.push_back(e);
    constexpr int kSamples = 37;
    for (int i = 0; i < kSamples; ++i) {
      const Vec2 q = c.a + (c.b - c.a) * ((i + 0.5) / kSamples);
      // Parts outside the face are clipped, not covered.
      if (!point_in_polygon(face.local, q) && distance_to_boundary(face.local, q) > tol) continue;
      bool covered = false;
      for (const CurveEdge& e : near)
        if (e.degree <= c.degree && distance_to_segment(q, e.a, e.b) <= tol) {
          covered = true;
          break;
        }
      EXPECT_TRUE(covered) << "face " << c.face << " segment " << c.a << "-" << c.b << " degree "
                           << c.degree << ": sample " << q << " on no element edge";
    }
  }
}

// The degrees of the element edges of face f through point q (within 1e-12:
// rounding of unit-size coordinates).
std::set<int> degrees_at(const Mesh& m, int f, const Vec2& q) {
  std::set<int> out;
  for (int i : m.face_elements[f]) {
    const Element& e = m.elements[i];
    for (int k = 0; k < 3; ++k)
      if (distance_to_segment(q, m.vertices[e.v[k]].local, m.vertices[e.v[(k + 1) % 3]].local) <
          1e-12)
        out.insert(e.edge_degree[k]);
  }
  return out;
}

bool same_mesh(const Mesh& a, const Mesh& b) {
  if (a.vertices.size() != b.vertices.size() || a.elements.size() != b.elements.size())
    return false;
  for (std::size_t i = 0; i < a.vertices.size(); ++i)
    if (!(a.vertices[i].position == b.vertices[i].position) ||
        !(a.vertices[i].local == b.vertices[i].local) || a.vertices[i].face != b.vertices[i].face)
      return false;
  for (std::size_t i = 0; i < a.elements.size(); ++i)
    if (a.elements[i].v != b.elements[i].v ||
        a.elements[i].edge_degree != b.elements[i].edge_degree)
      return false;
  return true;
}

// Refinement met the 20-degree bound everywhere but in thin parts and on
// elements flat to rounding (mesh.h), with no face left to the fallback.
// The angles come from the same doubles the refinement compared: 1e-9
// degrees is rounding of atan2.
void expect_angle_bound_outside_thin_parts(const DiscontinuityMeshStats& stats) {
  EXPECT_EQ(stats.faces_without_constraint_splitting, 0u);
  EXPECT_EQ(stats.refused_refinements, 0u);
  EXPECT_EQ(stats.skinny_elements_elsewhere, 0u);
  EXPECT_GE(stats.min_angle_outside_thin_parts, 20 - 1e-9);
}

// ---------------------------------------------------------------------------

TEST(DiscontinuityMesh, CrossFollowedWithTwentyDegreeMinimumAngle) {
  const Scene s = test::scene_of_polygons({in_plane(kSquare)}, {0});
  const std::vector<CriticalSegment> segs{segment(0, {0.5, 0}, {0.5, 1}, 1),
                                          segment(0, {0, 0.5}, {1, 0.5}, 2)};
  for (double max_edge : {2.0, 0.3, 0.05}) {
    DiscontinuityMeshStats stats;
    const Mesh m = discontinuity_mesh(s, segs, max_edge, &stats);
    SCOPED_TRACE(testing::Message() << "max_edge " << max_edge);
    check_mesh(s, segs, m, /*no_slivers=*/true);
    std::printf("cross, max_edge %g: %zu elements, min angle %.3f degrees\n", max_edge,
                m.elements.size(), m.min_angle_degrees);
    // CGAL compares squared sines in doubles; angles recomputed from world
    // coordinates differ by rounding, far below 1e-9 degrees.
    EXPECT_GE(m.min_angle_degrees, 20 - 1e-9);
    expect_angle_bound_outside_thin_parts(stats);
    EXPECT_EQ(stats.thin_elements, 0u);  // four right angles: nothing thin
    EXPECT_EQ(stats.arrangement_faces, 4u);
    EXPECT_EQ(stats.snapped_points, 0u);
    EXPECT_EQ(stats.snap_rounds, 1);
    for (const Element& e : m.elements)
      for (int k = 0; k < 3; ++k) {
        // World edge lengths: the size bound, to rounding (1e-12).
        const double len =
            length(m.vertices[e.v[(k + 1) % 3]].position - m.vertices[e.v[k]].position);
        EXPECT_LE(len, max_edge * (1 + 1e-12));
      }
    if (max_edge == 2.0) {
      // No boundary pre-splits at this size: the corners, the four ends of
      // the cross and its centre; 8 boundary and 4 inner edges.
      EXPECT_EQ(stats.arrangement_vertices, 9u);
      EXPECT_EQ(stats.arrangement_edges, 12u);
    }
  }
}

TEST(DiscontinuityMesh, EdgeDegreeIsTheLowestOfTheSegmentsOnIt) {
  // Overlapping collinear segments of degree 2 (x in [0.1, 0.6]) and 1
  // ([0.4, 0.9]), and a degree-0 segment along the bottom edge.
  const Scene s = test::scene_of_polygons({in_plane(kSquare)}, {0});
  const std::vector<CriticalSegment> segs{segment(0, {0.1, 0.5}, {0.6, 0.5}, 2),
                                          segment(0, {0.4, 0.5}, {0.9, 0.5}, 1),
                                          segment(0, {0.2, 0}, {0.7, 0}, 0)};
  const Mesh m = discontinuity_mesh(s, segs, 0.1);
  check_mesh(s, segs, m, true);
  // Points off the round numbers where refinement puts vertices.
  EXPECT_EQ(degrees_at(m, 0, {0.2345, 0.5}), (std::set<int>{2}));
  EXPECT_EQ(degrees_at(m, 0, {0.5123, 0.5}), (std::set<int>{1}));
  EXPECT_EQ(degrees_at(m, 0, {0.7321, 0.5}), (std::set<int>{1}));
  EXPECT_EQ(degrees_at(m, 0, {0.4567, 0}), (std::set<int>{0}));
  EXPECT_EQ(degrees_at(m, 0, {0.8765, 0}), (std::set<int>{kBoundary}));
  EXPECT_EQ(degrees_at(m, 0, {0, 0.4321}), (std::set<int>{kBoundary}));
}

// Paper figure 6: where an emitter edge and an occluder edge are parallel,
// two degree-2 curves coincide. Computed apart, they differ by rounding.
TEST(DiscontinuityMesh, NearlyCoincidentSegmentsBecomeOne) {
  const Scene s = test::scene_of_polygons({moved(in_plane(kSquare), 5)}, {0});
  const double tol = snap_tolerance(s.faces[0]);
  const Vec2 a(0.1, 0.3), b(0.9, 0.7);
  const Vec2 normal = Vec2(-0.4, 0.8) * (1 / length(Vec2(-0.4, 0.8)));
  const std::vector<CriticalSegment> one{segment(0, a, b, 2)};
  for (double offset : {1e-13, 1e-15}) {
    SCOPED_TRACE(testing::Message() << "offset " << offset);
    const Vec2 d = normal * offset;
    // The same segment shifted, and one crossing it at a tiny angle.
    for (const auto& [a2, b2] : {std::pair{a + d, b + d}, std::pair{a - d, b + d}}) {
      const std::vector<CriticalSegment> two{segment(0, a, b, 2), segment(0, a2, b2, 1)};
      for (double max_edge : {0.3, 0.07}) {
        DiscontinuityMeshStats stats;
        const Mesh m1 = discontinuity_mesh(s, one, max_edge);
        const Mesh m2 = discontinuity_mesh(s, two, max_edge, &stats);
        check_mesh(s, two, m2, /*no_slivers=*/true);
        EXPECT_GT(stats.snapped_points, 0u);
        EXPECT_EQ(stats.arrangement_faces, 1u);  // no sliver region between them
        EXPECT_EQ(stats.unsnapped_faces, 0u);
        // Snapping leaves one curve (one of the two inputs' end points), so
        // refinement sees the one-segment input moved by at most 1e-13: the
        // element counts agree to a few elements (they were equal here).
        EXPECT_EQ(m2.elements.size(), m1.elements.size());
        // The merged curve has the lower degree all along.
        EXPECT_EQ(degrees_at(m2, 0, a + (b - a) * 0.4321).count(2), 0u);
        double thinnest = INFINITY;
        for (const Element& e : m2.elements)
          thinnest = std::min(thinnest, thinness(local_corners(m2, e)));
        EXPECT_GE(thinnest, tol);
      }
    }
  }
}

TEST(DiscontinuityMesh, SegmentOutsideTheFaceChangesNothing) {
  const Scene s = test::scene_of_polygons({moved(in_plane(kLHexagon), 9)}, {0});
  // In the notch of the L (x, y in (1, 2)) and beyond the face.
  const std::vector<CriticalSegment> segs{segment(0, {1.2, 1.3}, {1.8, 1.9}, 0),
                                          segment(0, {3, 0}, {4, 1}, 1)};
  const Mesh with = discontinuity_mesh(s, segs, 0.2), without = discontinuity_mesh(s, {}, 0.2);
  EXPECT_TRUE(same_mesh(with, without));
}

TEST(DiscontinuityMesh, ClosedLoopEnclosesItsRegion) {
  const Scene s = test::scene_of_polygons({in_plane(kSquare)}, {0});
  const std::vector<CriticalSegment> segs{
      segment(0, {0.3, 0.3}, {0.7, 0.3}, 2), segment(0, {0.7, 0.3}, {0.7, 0.7}, 1),
      segment(0, {0.7, 0.7}, {0.3, 0.7}, 2), segment(0, {0.3, 0.7}, {0.3, 0.3}, 0)};
  DiscontinuityMeshStats stats;
  const Mesh m = discontinuity_mesh(s, segs, 0.1, &stats);
  check_mesh(s, segs, m, true);
  EXPECT_EQ(stats.arrangement_faces, 2u);
  // Elements lie wholly inside or outside the loop; inside ones add up to its
  // area (sums of unit-size areas: 1e-12).
  double inside = 0;
  for (const Element& e : m.elements) {
    const Vec2 c =
        (m.vertices[e.v[0]].local + m.vertices[e.v[1]].local + m.vertices[e.v[2]].local) *
        (1.0 / 3);
    if (c.x > 0.3 && c.x < 0.7 && c.y > 0.3 && c.y < 0.7) inside += e.area;
  }
  EXPECT_NEAR(inside, 0.16, 1e-12);
}

TEST(DiscontinuityMesh, NonConvexFaceClipsSegmentsAtTheNotch) {
  const Scene s = test::scene_of_polygons({in_plane(kLHexagon)}, {0});
  // Leaves the face through the notch and comes back; through the reflex
  // corner (1, 1); from a corner to the far side.
  const std::vector<CriticalSegment> segs{segment(0, {0.2, 1.8}, {1.8, 0.6}, 1),
                                          segment(0, {0.5, 1.5}, {1.5, 0.5}, 2),
                                          segment(0, {0, 0}, {1, 1.5}, 0)};
  DiscontinuityMeshStats stats;
  const Mesh m = discontinuity_mesh(s, segs, 0.15, &stats);
  check_mesh(s, segs, m, true);
  // No element reaches into the notch.
  for (const Element& e : m.elements) {
    const Vec2 c =
        (m.vertices[e.v[0]].local + m.vertices[e.v[1]].local + m.vertices[e.v[2]].local) *
        (1.0 / 3);
    EXPECT_FALSE(c.x > 1 && c.y > 1) << c;
  }
  // The corner-to-edge segment splits the face; the one through the reflex
  // corner and the first part of the one through the notch each close one
  // more region off against it; the rest dangles.
  EXPECT_EQ(stats.arrangement_faces, 4u);
}

TEST(DiscontinuityMesh, FacesOfOneObjectConformButForSegmentEnds) {
  // Two squares of one object sharing the edge x = 1 (a crease), meshed with
  // a loop inside each: the shared boundary pre-splits make the shared edge's
  // vertices the same in both. Then a segment ending on the shared edge: its
  // end is a vertex of one face only (a T-junction, as documented).
  const std::vector<Vec3> left{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  const std::vector<Vec3> right{{1, 0, 0}, {1, 0, 1}, {1, 1, 1}, {1, 1, 0}};
  const Scene s = test::scene_of_polygons({left, right}, {0, 0});
  auto shared_edge_points = [&](const Mesh& m, int f) {
    std::set<std::tuple<double, double, double>> out;
    for (int i : m.face_vertices[f]) {
      const Vec3 p = m.vertices[i].position;
      if (p.x == 1 && p.z == 0) out.insert({p.x, p.y, p.z});
    }
    return out;
  };
  std::vector<CriticalSegment> segs;
  for (int f : {0, 1}) {
    const std::vector<Vec2> q{{0.3, 0.3}, {0.7, 0.3}, {0.7, 0.7}, {0.3, 0.7}};
    for (int k = 0; k < 4; ++k) segs.push_back(segment(f, q[k], q[(k + 1) % 4], 2));
  }
  const Mesh m = discontinuity_mesh(s, segs, 0.2);
  check_mesh(s, segs, m);
  const auto p0 = shared_edge_points(m, 0), p1 = shared_edge_points(m, 1);
  EXPECT_GT(p0.size(), 2u);  // pre-split
  EXPECT_EQ(p0, p1);

  // Face 0's frame is the plane's own (x, y); the segment ends at (1, 0.55).
  segs.push_back(segment(0, {0.75, 0.55}, {1, 0.55}, 1));
  const Mesh t = discontinuity_mesh(s, segs, 0.2);
  check_mesh(s, segs, t);
  const auto t0 = shared_edge_points(t, 0), t1 = shared_edge_points(t, 1);
  EXPECT_TRUE(t0.count({1.0, 0.55, 0.0}));
  EXPECT_FALSE(t1.count({1.0, 0.55, 0.0}));  // the T-junction
  for (const auto& p : t1) EXPECT_TRUE(t0.count(p));
}

// Regression: face 624 of the random test (seed 2024). A segment from near
// corner 0 runs 1.7 degrees from the face's last edge, inside a 63-degree
// corner; CGAL's refinement split the two edges of that small angle on
// shells and the corner's first edge at midpoints, each encroaching the
// other, down to Steiner points 1e-81 from the corner, where world positions
// coincide and finish_mesh found an element of zero area. The face was then
// meshed without splitting constraints. Now the tip of the 1.7-degree angle
// is a thin part, not refined for angle, and refinement ends by itself.
TEST(DiscontinuityMesh, RefinementCascadeNextToACluster) {
  const Scene s =
      test::scene_of_polygons({{{1.1995162048412125, -2.5736656060468652, 5.4167678245833359},
                                {1.056637174162665, -2.5464355964751153, 5.0085945330805641},
                                {1.2297342323707183, -2.4519606654943056, 4.8468713082795105},
                                {1.4865419939931528, -2.405153927871492, 5.0875667318301607},
                                {1.3953539762870049, -2.4622846687592665, 5.2106600445722453}}},
                              {0});
  const std::vector<CriticalSegment> segs{
      segment(0, {0.56180066530365569, 0.043110714431409465},
              {0.23661634680833465, 0.40392113540499275}, 0),
      segment(0, {0.40753803540563321, 0.21427384029044547},
              {0.31165000406497861, 0.32066704250398897}, 0),
      segment(0, {5.7459859357301815e-15, 1.0170406728259158e-15},
              {0.19384718531929854, 0.36069847099278457}, 1)};
  DiscontinuityMeshStats stats;
  const Mesh m = discontinuity_mesh(s, segs, 0.3, &stats);
  check_mesh(s, segs, m);
  expect_angle_bound_outside_thin_parts(stats);
  EXPECT_LT(m.elements.size(), 1000u);
}

// Regression: face 696 of the random test (seed 2024). Segments 1 and 5
// share their lower end (after snapping) and diverge to upper ends 5e-7
// apart, 0.8 m away: an angle of 6e-7 radians, farther apart than the snap
// tolerance everywhere but at the shared end. Ruppert's refinement split both
// into pieces about as long as their distance (millions of Steiner points,
// ten minutes) until the Steiner budget stopped it, and the face was meshed
// without splitting constraints. Now the wedge between them is a thin part
// all along, not refined for angle.
TEST(DiscontinuityMesh, NearlyParallelSegmentsFartherApartThanTheTolerance) {
  const Scene s =
      test::scene_of_polygons({{{2.498327365159358, -2.8291907818587285, 4.9779054082658876},
                                {1.9283671588286357, -2.6462997871644958, 5.1652072499226866},
                                {2.5911797224894988, -1.8138893943001499, 5.3320391999443659},
                                {2.9003952004619706, -2.3145841186518261, 5.082662219844102}}},
                              {0});
  const double raw[][5] = {
      {0.31754842186810373, 0.77422971754617154, 0.14800216321404783, 0.874280315568286, 1},
      {0.10488965988916409, -0.017497288168163757, 0.31754842186810361, 0.77422971754617165, 0},
      {0.31754842186810373, 0.77422971754617154, 0.14800216321404777, 0.87428031556828611, 1},
      {0.31627772279887018, 0.77497956719070049, 0.31754842186810373, 0.77422971754617143, 0},
      {0.31754842186813775, 0.77422971754606917, 9.1878418638718022e-14, 5.6630806906979744e-14, 2},
      {0.31754799070523726, 0.77422997197881371, 0.11017238890779252, 0.0021702730882185535, 2},
      {0.31743582931510594, 1.0315540240412742, 0.31754842186810361, 0.77422971754617165, 0},
      {0.18121540032605823, 0.85468091973505889, 0.26843423903355429, 0.80321238813396034, 1}};
  std::vector<CriticalSegment> segs;
  for (const auto& r : raw) segs.push_back(segment(0, {r[0], r[1]}, {r[2], r[3]}, int(r[4])));
  DiscontinuityMeshStats stats;
  const Mesh m = discontinuity_mesh(s, segs, 0.3, &stats);
  check_mesh(s, segs, m);
  expect_angle_bound_outside_thin_parts(stats);
  EXPECT_GT(stats.thin_elements, 0u);
  EXPECT_LT(m.elements.size(), 1000u);
  EXPECT_LT(stats.seconds, 2.0);  // took 10 minutes
  for (const Element& e : m.elements)
    for (int k = 0; k < 3; ++k)  // the size bound still holds (1e-12: rounding)
      EXPECT_LE(length(m.vertices[e.v[(k + 1) % 3]].position - m.vertices[e.v[k]].position),
                0.3 * (1 + 1e-12));
}

// The triangulation's fallback (face_triangulation.cpp): refinement that
// stops at its Steiner budget (1000 + 100 per input point + 20 area /
// max_edge^2) meshes the face again without splitting constraints, its
// critical edges cut into pieces at most kPieceLength * max_edge long (cdt.h),
// which keeps the size bound. The input that reaches it: on a 2 m x 0.2 m
// face, a zigzag of 400 pieces between two lines 5 cm apart, each corner
// 1e-8 m from its line (50 snap tolerances: it stays a feature). The corners
// are 4.75 mm apart, so the zigzag's parallel pieces (9.5 mm apart) are no
// thin strip (narrower than max_edge / 8 = 7.8 mm), and each corner's gap to
// its line is a feature 1e-8 wide that Ruppert's refinement grades up to
// max_edge with about 150 Steiner points, more than the 100 the budget gives
// per input point. Oracles: the face covered (check_mesh: element areas sum
// to the face's), every segment on element edges of its degree (the lines
// degree 1, the zigzag 2: an edge given the wrong degree fails this), no
// element edge over max_edge (1e-12: rounding of the world coordinates; the
// bound is what the fallback keeps). Tried: the fallback without cutting the
// curves (each a constraint up to 1.96 m long) stops at its check of the
// size bound; the curve degrees dropped to 2 fail check_mesh.
TEST(DiscontinuityMesh, StoppedRefinementFallsBackWithoutSplittingConstraints) {
  const double length_x = 2, max_edge = 0.0625, gap = 1e-8, y0 = 0.075, height = 0.05;
  const int corners = 400;
  const Scene s =
      test::scene_of_polygons({in_plane({{0, 0}, {length_x, 0}, {length_x, 0.2}, {0, 0.2}})}, {0});
  std::vector<CriticalSegment> segs{
      segment(0, {0.02, y0}, {length_x - 0.02, y0}, 1),
      segment(0, {0.02, y0 + height}, {length_x - 0.02, y0 + height}, 1)};
  Vec2 prev{0.05, y0 + gap};
  for (int i = 1; i <= corners; ++i) {
    const Vec2 next{0.05 + (length_x - 0.1) * i / corners, i % 2 ? y0 + height - gap : y0 + gap};
    segs.push_back(segment(0, prev, next, 2));
    prev = next;
  }
  DiscontinuityMeshStats stats;
  const Mesh m = discontinuity_mesh(s, segs, max_edge, &stats);
  EXPECT_EQ(stats.faces_without_constraint_splitting, 1u);
  check_mesh(s, segs, m);
  for (const Element& e : m.elements)
    for (int k = 0; k < 3; ++k)
      EXPECT_LE(length(m.vertices[e.v[(k + 1) % 3]].position - m.vertices[e.v[k]].position),
                max_edge * (1 + 1e-12));
}

// Regression: face 313 of the random test (seed 2024). Five segments leave
// one point (after snapping) nearly along one line, two of them repeating
// each other to 1e-12. Snapping leaves faces of three points of nearly
// straight constraints, the middle one off the line by rounding, flat to
// rounding; refinement for angle could not improve them (their circumcentres
// lie far beyond their own constrained edges, which nothing encroaches) and
// the guard refused five refinements. They are now refined for size only.
TEST(DiscontinuityMesh, FacesFlatToRoundingAreNotRefinedForAngle) {
  const Scene s =
      test::scene_of_polygons({{{2.7602294207431797, -2.8889611984040053, 5.3943298459169586},
                                {2.7091231210252453, -2.7420051601533624, 5.1258351676965797},
                                {2.7333165813970646, -2.4614983782226769, 4.8330386765911104},
                                {2.9794881117526, -1.9559629221346475, 4.6709136759978769},
                                {3.2309601356763538, -1.9539624839615888, 5.1223234202584873},
                                {3.2524651407567151, -2.3443435393915326, 5.6293775100132546}}},
                              {0});
  const double raw[][5] = {
      {-0.026522911950773869, 0.77035598141654382, 0.035969455156963516, 0.83719830396820516, 2},
      {-0.026522911950772693, 0.77035598141654404, -0.023619166565836264, 0.68601691525556308, 2},
      {-0.02652291194963027, 0.77035598141690997, -0.024939577306101905, 0.72436814582854658, 0},
      {-0.026522911949642278, 0.7703559814169102, -0.024939577307200582, 0.7243681458290312, 2},
      {-0.024389261600566533, 0.70838426757965456, 0.36169944677118226, 0.018497600276195413, 0},
      {-0.02652291195077279, 0.77035598141654393, -0.023619166565845433, 0.6860169152555553, 1}};
  std::vector<CriticalSegment> segs;
  for (const auto& r : raw) segs.push_back(segment(0, {r[0], r[1]}, {r[2], r[3]}, int(r[4])));
  DiscontinuityMeshStats stats;
  const Mesh m = discontinuity_mesh(s, segs, 0.3, &stats);
  check_mesh(s, segs, m);
  expect_angle_bound_outside_thin_parts(stats);
  EXPECT_GT(stats.flat_elements, 0u);
}

// The benchmark's general case (bench/discontinuity_bench.cpp) with one box:
// a floor 0.55 m square under a 0.13 x 0.105 m light 0.548 m above it, and a
// box 0.05 m wide and 0.04 m tall floating 1 mm above the floor, turned about
// the vertical. The shadows of its bottom edges are strips about 0.2 mm wide
// along the box's outline; turned by a small angle, the shadow of a box edge
// and the shadow of the light edge nearly parallel to it leave a common point
// at about that angle. CGAL's Ruppert refinement (mesh_polygon) split both
// kinds of thin part into pieces as short as they are wide: in the
// benchmark's 107-face scene one box at 0.066 degrees made 88% of 3.7
// million floor elements (docs/PERFORMANCE.md), before a Steiner budget made
// the mesher fall back. Now they are refined for size only.
TEST(DiscontinuityMesh, ShadowOfABoxNearlyParallelToTheLightStaysSmall) {
  for (double degrees : {0.0, 0.066, 1.0, 30.0}) {
    SCOPED_TRACE(testing::Message() << "box turned by " << degrees << " degrees");
    Scene s;
    const int white = test::add_material(s, "white", Rgb::all(0.7));
    const int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(10));
    const int floor = test::add_rect_z(s, 0, 0.55, 0, 0.55, 0, true, white, 0);
    test::add_rect_z(s, 0.21, 0.34, 0.22, 0.325, 0.548, false, lamp, 1);
    const double a = degrees * kPi / 180, c = 0.025 * std::cos(a), sn = 0.025 * std::sin(a);
    const double ux[4] = {-1, 1, 1, -1}, uy[4] = {-1, -1, 1, 1};  // counter-clockwise from +z
    Vec3 bottom[4], top[4];
    for (int i = 0; i < 4; ++i) {
      const double x = 0.33 + c * ux[i] - sn * uy[i], y = 0.31 + sn * ux[i] + c * uy[i];
      bottom[i] = {x, y, 0.001};
      top[i] = {x, y, 0.041};
    }
    test::add_face(s, {top[0], top[1], top[2], top[3]}, white, 2);
    for (int i = 0; i < 4; ++i)
      test::add_face(s, {bottom[i], bottom[(i + 1) % 4], top[(i + 1) % 4], top[i]}, white, 2);
    const std::vector<CriticalSegment> segs = discontinuity::critical_segments(s, {});
    DiscontinuityMeshStats stats;
    const Mesh m = discontinuity_mesh(s, segs, 0.05, &stats);
    check_mesh(s, segs, m);
    expect_angle_bound_outside_thin_parts(stats);
    std::printf(
        "box turned %.3f degrees: %zu segments, %zu floor elements (%zu thin, %zu flat), %zu "
        "Steiner points, %.3f s\n",
        degrees, segs.size(), m.face_elements[floor].size(), stats.thin_elements,
        stats.flat_elements, stats.steiner_points, stats.seconds);
    EXPECT_GT(stats.thin_elements, 0u);
    // Measured: 688 to 776 floor elements. CGAL's refinement made 1,180
    // (not turned) and 4,396 (30 degrees), and at 0.066 and 1 degree fell
    // back to meshing without constraint splitting.
    EXPECT_LT(m.face_elements[floor].size(), 1000u);
    EXPECT_LT(stats.seconds, 2.0);
  }
}

TEST(DiscontinuityMesh, RejectsNonPositiveMaxEdge) {
  const Scene s = test::scene_of_polygons({in_plane(kSquare)}, {0});
  EXPECT_THROW(discontinuity_mesh(s, {}, 0), InputError);
  EXPECT_THROW(discontinuity_mesh(s, {}, -1), InputError);
  EXPECT_THROW(discontinuity_mesh(s, {}, INFINITY), InputError);
  EXPECT_THROW(discontinuity_mesh(s, {}, NAN), InputError);
}

// ---------------------------------------------------------------------------
// Degenerate cases from tests/data/mesh/degenerate_cases.txt.

struct DataCase {
  std::string name;
  int line = 0;
  std::vector<Vec2> polygon;
  std::vector<std::tuple<Vec2, Vec2, int>> segments;
  double max_edge = 0.25;
  int regions = -1;
  bool snapped = false, no_slivers = false;
  std::string like;
  int like_margin = 0;
};

// "v", "v+d" or "v-d" (the sum in doubles).
double parse_number(const std::string& token) {
  const char* s = token.c_str();
  char* end = nullptr;
  const double v = std::strtod(s, &end);
  if (end == s) ADD_FAILURE() << "not a number: " << token;
  if (*end == 0) return v;
  const char* rest = end;
  const double d = std::strtod(rest, &end);
  if (*end != 0) ADD_FAILURE() << "not a number: " << token;
  return v + d;
}

std::vector<DataCase> read_cases() {
  const std::string path =
      std::string(PENUMBRA_SOURCE_DIR) + "/tests/data/mesh/degenerate_cases.txt";
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << "cannot open " << path;
  std::vector<DataCase> cases;
  DataCase c;
  int line_number = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    std::istringstream words(line);
    std::string key;
    if (!(words >> key) || key[0] == '#') continue;
    std::vector<std::string> args;
    for (std::string w; words >> w;) args.push_back(w);
    const std::string where = path + ":" + std::to_string(line_number);
    if (key == "case") {
      c = DataCase();
      c.name = args.at(0);
      c.line = line_number;
    } else if (key == "polygon") {
      EXPECT_EQ(args.size() % 2, 0u) << where;
      for (std::size_t i = 0; i + 1 < args.size(); i += 2)
        c.polygon.push_back({parse_number(args[i]), parse_number(args[i + 1])});
    } else if (key == "segment") {
      EXPECT_EQ(args.size(), 5u) << where;
      c.segments.push_back({{parse_number(args[0]), parse_number(args[1])},
                            {parse_number(args[2]), parse_number(args[3])},
                            std::stoi(args[4])});
    } else if (key == "max_edge") {
      c.max_edge = parse_number(args.at(0));
    } else if (key == "expect") {
      const std::string what = args.at(0);
      if (what == "regions")
        c.regions = std::stoi(args.at(1));
      else if (what == "snapped")
        c.snapped = true;
      else if (what == "no_slivers")
        c.no_slivers = true;
      else if (what == "like") {
        c.like = args.at(1);
        c.like_margin = std::stoi(args.at(2));
      } else
        ADD_FAILURE() << where << ": unknown expectation " << what;
    } else if (key == "end") {
      cases.push_back(c);
    } else {
      ADD_FAILURE() << where << ": unknown key " << key;
    }
  }
  return cases;
}

TEST(DiscontinuityMesh, DegenerateCasesFromData) {
  const std::vector<DataCase> cases = read_cases();
  EXPECT_GE(cases.size(), 10u);
  for (bool move : {false, true}) {
    std::map<std::string, std::size_t> element_count;
    for (const DataCase& c : cases) {
      SCOPED_TRACE(testing::Message()
                   << "case " << c.name << " (line " << c.line << "), moved " << move);
      std::vector<Vec3> poly = in_plane(c.polygon);
      if (move) poly = moved(poly, 17);
      const Scene s = test::scene_of_polygons({poly}, {0});
      std::vector<CriticalSegment> segs;
      for (const auto& [a, b, degree] : c.segments) segs.push_back(segment(0, a, b, degree));
      DiscontinuityMeshStats stats;
      const Mesh m = discontinuity_mesh(s, segs, c.max_edge, &stats);
      check_mesh(s, segs, m, c.no_slivers);
      EXPECT_EQ(stats.unsnapped_faces, 0u);
      if (c.regions >= 0) {
        EXPECT_EQ(stats.arrangement_faces, std::size_t(c.regions));
      }
      if (c.snapped) {
        EXPECT_GT(stats.snapped_points, 0u);
      }
      if (!c.like.empty()) {
        ASSERT_TRUE(element_count.count(c.like)) << "case " << c.like << " must come first";
        EXPECT_NEAR(double(m.elements.size()), double(element_count[c.like]), c.like_margin);
      }
      element_count[c.name] = m.elements.size();
      std::printf("%-32s moved %d: %5zu elements, min angle %6.2f, %zu snapped in %d rounds\n",
                  c.name.c_str(), int(move), m.elements.size(), m.min_angle_degrees,
                  stats.snapped_points, stats.snap_rounds);
    }
  }
}

// Regression inputs that other tests found, kept as data with their story:
// tests/data/mesh/regression_*.txt, lines "face x y z x y z ..." (world
// corners; each face its own object), "segment FACE ax ay bx by DEGREE" and
// "max_edge H".
TEST(DiscontinuityMesh, RegressionInputsFromData) {
  namespace fs = std::filesystem;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(fs::path(PENUMBRA_SOURCE_DIR) / "tests/data/mesh"))
    if (e.path().filename().string().rfind("regression_", 0) == 0) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  EXPECT_GE(files.size(), 2u);
  for (const fs::path& path : files) {
    SCOPED_TRACE(path.filename().string());
    std::ifstream in(path);
    std::vector<std::vector<Vec3>> faces;
    std::vector<CriticalSegment> segs;
    double max_edge = 0.25;
    for (std::string line; std::getline(in, line);) {
      std::istringstream words(line);
      std::string key;
      if (!(words >> key) || key[0] == '#') continue;
      if (key == "face") {
        faces.emplace_back();
        for (double x, y, z; words >> x >> y >> z;) faces.back().push_back(Vec3(x, y, z));
      } else if (key == "segment") {
        CriticalSegment c;
        words >> c.face >> c.a.x >> c.a.y >> c.b.x >> c.b.y >> c.degree;
        EXPECT_FALSE(words.fail()) << line;
        segs.push_back(c);
      } else if (key == "max_edge") {
        words >> max_edge;
      } else {
        ADD_FAILURE() << "unknown key " << key;
      }
    }
    std::vector<int> objects(faces.size());
    for (std::size_t f = 0; f < faces.size(); ++f) objects[f] = int(f);
    const Scene s = test::scene_of_polygons(faces, objects);
    DiscontinuityMeshStats stats;
    const Mesh m = discontinuity_mesh(s, segs, max_edge, &stats);
    check_mesh(s, segs, m);
    EXPECT_EQ(stats.unsnapped_faces, 0u);
    EXPECT_LT(stats.seconds, 2.0);
  }
}

// ---------------------------------------------------------------------------
// Random faces with random, perturbed segments.

// A random star-shaped polygon (3 to 7 corners, possibly non-convex) in the
// z = 0 plane, `scale` metres across.
std::vector<Vec3> random_polygon(Rng& rng, double scale) {
  const int n = 3 + int(rng.uniform() * 5);
  std::vector<Vec3> poly;
  for (int k = 0; k < n; ++k) {
    const double a = 2 * kPi * (k + 0.8 * rng.uniform()) / n,
                 r = scale * (0.3 + 0.7 * rng.uniform());
    poly.push_back(Vec3(r * std::cos(a), r * std::sin(a), 0));
  }
  return poly;
}

// Segments of the kinds critical curves produce: ending at corners, on edges,
// on or at the end of other segments, repeating or overlapping other
// segments, crossing the boundary; each end point moved by a random
// 0 to 1e-12 of the face size (rounding of the curve computation).
std::vector<CriticalSegment> random_segments(Rng& rng, int face_index, const Face& face,
                                             int count) {
  const std::vector<Vec2>& c = face.local;
  const int n = int(c.size());
  const double size = polygon_diameter(face.vertices);
  Vec2 lo(INFINITY, INFINITY), hi(-INFINITY, -INFINITY);
  for (const Vec2& p : c) {
    lo = Vec2(std::min(lo.x, p.x), std::min(lo.y, p.y));
    hi = Vec2(std::max(hi.x, p.x), std::max(hi.y, p.y));
  }
  auto jitter = [&](Vec2 p) {
    static const double kScales[] = {0, 0, 1e-16, 1e-15, 1e-14, 1e-13, 1e-12};
    const double r = size * kScales[int(rng.uniform() * 7)], a = 2 * kPi * rng.uniform();
    return p + Vec2(std::cos(a), std::sin(a)) * r;
  };
  std::vector<CriticalSegment> out;
  auto point = [&]() -> Vec2 {
    const double u = rng.uniform();
    if (u < 0.3 || out.empty()) {
      if (u < 0.1) return c[int(rng.uniform() * n)];  // a corner
      if (u < 0.2) {                                  // on an edge
        const int k = int(rng.uniform() * n);
        return c[k] + (c[(k + 1) % n] - c[k]) * rng.uniform();
      }
      // Anywhere in the bounding box grown by 20%: often outside.
      const Vec2 d = hi - lo;
      return Vec2(lo.x - 0.2 * d.x + 1.4 * d.x * rng.uniform(),
                  lo.y - 0.2 * d.y + 1.4 * d.y * rng.uniform());
    }
    const CriticalSegment& o = out[int(rng.uniform() * out.size())];
    if (u < 0.6) return rng.uniform() < 0.5 ? o.a : o.b;  // another segment's end
    return o.a + (o.b - o.a) * rng.uniform();             // on another segment
  };
  while (int(out.size()) < count) {
    CriticalSegment s = segment(face_index, {}, {}, int(rng.uniform() * 3));
    const double u = rng.uniform();
    if (u < 0.15 && !out.empty()) {  // a repeat of another one (figure 6)
      const CriticalSegment& o = out[int(rng.uniform() * out.size())];
      s.a = o.a;
      s.b = o.b;
    } else if (u < 0.25 && !out.empty()) {  // overlapping another one, collinear
      const CriticalSegment& o = out[int(rng.uniform() * out.size())];
      const double t0 = -0.3 + 0.6 * rng.uniform(), t1 = t0 + 0.2 + 0.8 * rng.uniform();
      s.a = o.a + (o.b - o.a) * t0;
      s.b = o.a + (o.b - o.a) * t1;
    } else {
      s.a = point();
      s.b = point();
    }
    s.a = jitter(s.a);
    s.b = jitter(s.b);
    if (length(s.b - s.a) > 1e-3 * size) out.push_back(s);
  }
  return out;
}

struct RandomScene {
  Scene scene;
  std::vector<CriticalSegment> segments;
};

RandomScene random_scene(std::uint64_t seed, int faces) {
  Rng rng(seed);
  std::vector<std::vector<Vec3>> polys;
  std::vector<int> objects;
  for (int f = 0; f < faces; ++f) {
    polys.push_back(moved(random_polygon(rng, 0.05 + rng.uniform()), seed * 7919 + f));
    objects.push_back(f);
  }
  RandomScene r;
  r.scene = test::scene_of_polygons(polys, objects);
  for (int f = 0; f < faces; ++f) {
    const auto segs = random_segments(rng, f, r.scene.faces[f], 1 + int(rng.uniform() * 8));
    r.segments.insert(r.segments.end(), segs.begin(), segs.end());
  }
  return r;
}

TEST(DiscontinuityMesh, RandomSmallFacesStayValid) {
  const RandomScene r = random_scene(2024, 1000);
  const auto start = std::chrono::steady_clock::now();
  DiscontinuityMeshStats stats;
  const Mesh m = discontinuity_mesh(r.scene, r.segments, 0.3, &stats);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  check_mesh(r.scene, r.segments, m);
  std::printf(
      "1000 random faces, %zu segments: %zu elements, %zu arrangement vertices, %zu regions, "
      "%zu snapped, at most %d rounds, %zu faces without constraint splitting, %zu Steiner "
      "points, %zu thin and %zu flat elements, min angle %.2g (%.2f outside thin parts), %.2f s\n",
      r.segments.size(), m.elements.size(), stats.arrangement_vertices, stats.arrangement_faces,
      stats.snapped_points, stats.snap_rounds, stats.faces_without_constraint_splitting,
      stats.steiner_points, stats.thin_elements, stats.flat_elements, m.min_angle_degrees,
      stats.min_angle_outside_thin_parts, seconds);
  EXPECT_GT(stats.snapped_points, 100u);  // the perturbations did need snapping
  EXPECT_EQ(stats.unsnapped_faces, 0u);
  // Seven faces fell back to meshing without constraint splitting with
  // CGAL's refinement (mesh_polygon), and the mesh had 169,693 elements.
  expect_angle_bound_outside_thin_parts(stats);
}

TEST(DiscontinuityMesh, DeterministicAndIndependentOfThreadCount) {
  const RandomScene r = random_scene(77, 60);
  const Mesh a = discontinuity_mesh(r.scene, r.segments, 0.2);
  Mesh b;
  {
    tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
    b = discontinuity_mesh(r.scene, r.segments, 0.2);
  }
  const Mesh c = discontinuity_mesh(r.scene, r.segments, 0.2);
  EXPECT_TRUE(same_mesh(a, b));
  EXPECT_TRUE(same_mesh(a, c));
}

TEST(DiscontinuityMesh, Timing) {
  // One 1 m square with n random segments 0.01 to 0.5 m long (end points
  // uniform, directions uniform), at the default element size of a 1 m
  // scene.
  for (int n : {100, 1000}) {
    Rng rng(n);
    const Scene s = test::scene_of_polygons({in_plane(kSquare)}, {0});
    std::vector<CriticalSegment> segs;
    for (int i = 0; i < n; ++i) {
      const Vec2 a(-0.1 + 1.2 * rng.uniform(), -0.1 + 1.2 * rng.uniform());
      const double len = 0.01 + 0.49 * rng.uniform(), t = 2 * kPi * rng.uniform();
      segs.push_back(
          segment(0, a, a + Vec2(std::cos(t), std::sin(t)) * len, int(rng.uniform() * 3)));
    }
    DiscontinuityMeshStats stats;
    const Mesh m = discontinuity_mesh(s, segs, std::sqrt(2.0) / 16, &stats);
    std::printf(
        "%d random segments: %zu arrangement vertices, %zu edges, %zu regions, %zu elements, min "
        "angle %.2f, %zu snapped, constraints split %d, %.3f s\n",
        n, stats.arrangement_vertices, stats.arrangement_edges, stats.arrangement_faces,
        m.elements.size(), m.min_angle_degrees, stats.snapped_points,
        int(stats.faces_without_constraint_splitting == 0), stats.seconds);
    check_mesh(s, segs, m);
    expect_angle_bound_outside_thin_parts(stats);
  }
}

}  // namespace
}  // namespace penumbra::mesh
