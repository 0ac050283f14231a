// Tests of the shared constrained Delaunay refinement (mesh/cdt.h) with what
// the discontinuity mesher will feed it: interior segments, crossing segments,
// segments ending on boundary points.
#include "mesh/cdt.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <tuple>
#include <vector>

#include "geometry/polygon.h"

namespace penumbra::mesh {
namespace {

double triangle_area(const CdtMesh& m, const CdtTriangle& t) {
  const Vec2 a = m.vertices[t.v[0]].p, b = m.vertices[t.v[1]].p, c = m.vertices[t.v[2]].p;
  return 0.5 * cross(b - a, c - a);
}

TEST(MeshPolygon, SegmentsBecomeLabelledEdges) {
  CdtInput in;
  in.outer = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  in.edge_points = {{{0.5, 0}}, {}, {}, {}};                  // point 4
  in.interior_points = {{0.5, 0.6}, {0.2, 0.3}, {0.8, 0.3}};  // points 5, 6, 7
  // Segment 0 runs up from the boundary point; segment 1 crosses it at
  // (0.5, 0.3), where CGAL inserts the intersection.
  in.segments = {{4, 5}, {6, 7}};
  in.max_edge = 0.1;
  const CdtMesh m = mesh_polygon(in);

  // Input points come first, in order.
  for (int i = 0; i < 8; ++i) EXPECT_EQ(m.input_vertex[i], i);
  EXPECT_EQ(m.vertices[4].outer_edge, 0);
  EXPECT_EQ(m.vertices[5].outer_edge, -1);

  double area = 0, seg_length[2] = {0, 0}, outer_length[4] = {0, 0, 0, 0};
  for (const CdtTriangle& t : m.triangles) {
    EXPECT_GT(triangle_area(m, t), 0);  // counter-clockwise
    area += triangle_area(m, t);
    for (int k = 0; k < 3; ++k) {
      const Vec2 a = m.vertices[t.v[k]].p, b = m.vertices[t.v[(k + 1) % 3]].p;
      EXPECT_LE(length(b - a), in.max_edge);
      // Each labelled edge is counted from its two triangles (segments) or
      // its one triangle (boundary).
      if (t.segment[k] == 0) {
        EXPECT_NEAR(a.x, 0.5, 1e-15);  // on x = 0.5 up to rounding
        seg_length[0] += 0.5 * length(b - a);
      }
      if (t.segment[k] == 1) {
        EXPECT_NEAR(a.y, 0.3, 1e-15);
        seg_length[1] += 0.5 * length(b - a);
      }
      if (t.outer_edge[k] >= 0) outer_length[t.outer_edge[k]] += length(b - a);
    }
  }
  // Sums of a few dozen lengths of unit-size coordinates: 1e-12.
  EXPECT_NEAR(area, 1, 1e-12);
  EXPECT_NEAR(seg_length[0], 0.6, 1e-12);
  EXPECT_NEAR(seg_length[1], 0.6, 1e-12);
  for (double l : outer_length) EXPECT_NEAR(l, 1, 1e-12);
  std::printf("square with 2 segments: %zu triangles, min angle %.2f\n", m.triangles.size(),
              m.min_angle_degrees);
  EXPECT_GE(m.min_angle_degrees, 20 - 1e-9);
}

TEST(MeshPolygon, NonConvexPolygonMeshesOnlyItsInside) {
  // A U shape: the notch between the arms is inside the convex hull but not
  // the polygon.
  CdtInput in;
  in.outer = {{0, 0}, {3, 0}, {3, 2}, {2, 2}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  in.max_edge = 0.25;
  const CdtMesh m = mesh_polygon(in);
  double area = 0;
  for (const CdtTriangle& t : m.triangles) {
    area += triangle_area(m, t);
    const Vec2 c = (m.vertices[t.v[0]].p + m.vertices[t.v[1]].p + m.vertices[t.v[2]].p) * (1.0 / 3);
    EXPECT_FALSE(c.x > 1 && c.x < 2 && c.y > 1) << "triangle in the notch";
  }
  EXPECT_NEAR(area, 5, 1e-12);  // 3 x 2 minus the 1 x 1 notch
}

TEST(MeshPolygon, SmallInputAngleTerminates) {
  // A 5-degree wedge: refinement cannot reach 20 degrees at the tip, but must
  // terminate and still bound every edge.
  CdtInput in;
  const double a = 5 * 3.14159265358979323846 / 180;
  in.outer = {{0, 0}, {1, 0}, {std::cos(a), std::sin(a)}};
  in.max_edge = 0.05;
  const CdtMesh m = mesh_polygon(in);
  double area = 0;
  for (const CdtTriangle& t : m.triangles) area += triangle_area(m, t);
  EXPECT_NEAR(area, 0.5 * std::sin(a), 1e-12);
  std::printf("5-degree wedge: %zu triangles, min angle %.2f\n", m.triangles.size(),
              m.min_angle_degrees);
}

TEST(MeshPolygon, KeepingConstraintsStillRefinesRightTrianglePairs) {
  // Regression: trial 1663 of the random star polygons (seed 1), a convex
  // quadrilateral with its edges pre-split as the uniform mesher does. With
  // CGAL's Mesh_2::Do_not_refine_edges, refinement without splitting
  // constraints left two right triangles with a common hypotenuse 1.23 times
  // max_edge: the circumcentre of each is the midpoint of that edge, and
  // Do_not_refine_edges drops refinement points that fall on any edge.
  const std::vector<Vec3> quad{{0.64498947707708199, 0.32696440449815695, 0},
                               {-0.098258250739242353, 0.04085923512645287, 0},
                               {-0.20927576221796923, -0.29056275780216745, 0},
                               {0.66907915310449084, -0.56825317821540788, 0}};
  const double max_edge = 0.0229209055279662;
  const Frame frame = Frame::of_polygon(quad);
  CdtInput in;
  in.outer = to_local(frame, quad);
  in.edge_points.resize(4);
  for (int k = 0; k < 4; ++k) {
    // The uniform mesher's split: end points in lexicographic order.
    Vec3 a = quad[k], b = quad[(k + 1) % 4];
    const Vec2 start = in.outer[k];
    if (std::make_tuple(b.x, b.y, b.z) < std::make_tuple(a.x, a.y, a.z)) std::swap(a, b);
    const int n = int(std::ceil(length(b - a) / (0.70710678118654752 * max_edge)));
    for (int i = 1; i < n; ++i)
      in.edge_points[k].push_back(frame.to_local(a + (b - a) * (double(i) / double(n))));
    std::sort(in.edge_points[k].begin(), in.edge_points[k].end(),
              [&](const Vec2& p, const Vec2& q) { return length(p - start) < length(q - start); });
  }
  in.max_edge = max_edge;
  in.split_constraints = false;
  const CdtMesh m = mesh_polygon(in);
  EXPECT_TRUE(m.size_bound_met);
  for (const CdtVertex& v : m.vertices) EXPECT_TRUE(v.input >= 0 || v.outer_edge < 0);  // no split
  double area = 0;
  for (const CdtTriangle& t : m.triangles) area += triangle_area(m, t);
  // Sum of ~4,700 areas of unit-size coordinates: 1e-12.
  EXPECT_NEAR(area, signed_area(in.outer), 1e-12);
}

}  // namespace
}  // namespace penumbra::mesh
