// Tests of the constrained Delaunay refinements (mesh/cdt.h) with what the
// discontinuity mesher feeds them: interior segments, crossing segments,
// segments ending on boundary points, and (refine_outside_thin_parts) the
// thin parts that critical curves make: strips between nearly parallel
// segments and small angles between segments from one point.
#include "mesh/cdt.h"
#include "mesh/thin_parts.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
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

// ---------------------------------------------------------------------------
// refine_outside_thin_parts and ThinParts.

struct Summary {
  double area = 0;
  double longest = 0;
  std::size_t skinny = 0;           // triangles with an angle under 20 degrees
  std::size_t skinny_not_thin = 0;  // of those, with the centroid outside thin parts
};

Summary summarize(const CdtInput& in, const CdtMesh& m) {
  const ThinParts thin(in, in.max_edge * kThinFraction);
  Summary out;
  for (const CdtTriangle& t : m.triangles) {
    const Vec2 a = m.vertices[t.v[0]].p, b = m.vertices[t.v[1]].p, c = m.vertices[t.v[2]].p;
    EXPECT_GT(triangle_area(m, t), 0);  // counter-clockwise, not flat
    out.area += triangle_area(m, t);
    out.longest = std::max({out.longest, length(b - a), length(c - b), length(a - c)});
    double smallest = 180;
    const std::array<Vec2, 3> p{a, b, c};
    for (int k = 0; k < 3; ++k) {
      const Vec2 e1 = p[(k + 1) % 3] - p[k], e2 = p[(k + 2) % 3] - p[k];
      smallest = std::min(smallest, std::atan2(std::abs(cross(e1, e2)), dot(e1, e2)) * 180 / kPi);
    }
    // 1e-9 degrees: the refinement compares squared sines, this atan2.
    if (smallest < 20 - 1e-9) {
      ++out.skinny;
      if (!thin.contains((a + b + c) * (1.0 / 3))) ++out.skinny_not_thin;
    }
  }
  return out;
}

TEST(ThinParts, StripsAndTipsOfSmallAnglesButNotCrossingsOrStraightCurves) {
  CdtInput in;
  in.outer = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  // Points 4..: a strip 0.01 wide; a 30-degree angle at (5, 5); a right-angle
  // crossing at (2, 8); a straight curve in two pieces.
  const double a30 = 30 * kPi / 180;
  in.interior_points = {{1, 1},
                        {3, 1},
                        {1, 1.01},
                        {3, 1.01},
                        {5, 5},
                        {7, 5},
                        {5 + 2 * std::cos(a30), 5 + 2 * std::sin(a30)},
                        {1, 8},
                        {3, 8},
                        {2, 7},
                        {2, 9},
                        {6, 8},
                        {7, 8},
                        {8, 8}};
  in.segments = {{4, 5}, {6, 7}, {8, 9}, {8, 10}, {11, 12}, {13, 14}, {15, 16}, {16, 17}};
  in.max_edge = 1.6;  // h = 0.1
  const ThinParts thin(in, 0.1);
  EXPECT_TRUE(thin.contains({2, 1.005}));     // inside the strip
  EXPECT_FALSE(thin.contains({2, 0.99}));     // beside it, outside
  EXPECT_FALSE(thin.contains({2, 1.2}));      // too far from the lower segment
  EXPECT_TRUE(thin.contains({5.15, 5.03}));   // the 30-degree tip (0.03 and 0.1 from its sides)
  EXPECT_FALSE(thin.contains({5.5, 5.6}));    // farther out, the angle is wide
  EXPECT_FALSE(thin.contains({4.95, 4.97}));  // behind the tip, in the other angle
  EXPECT_FALSE(thin.contains({2.05, 8.05}));  // next to a right-angle crossing
  EXPECT_FALSE(thin.contains({7.02, 8.01}));  // next to the joint of a straight curve
  EXPECT_FALSE(thin.contains({5, 2}));        // nothing near
}

// The narrowest thin part at a point, by its definition (cdt.h, ThinParts):
// every pair of features within h of x, nothing pruned. The oracle for
// ThinParts::find's nearest-first search over its grid. Features: the
// boundary edges of `in` (no edge points), then its segments.
struct AllPairs {
  bool found = false;
  double width = 0;
  Vec2 normal;
};
AllPairs all_pairs(const CdtInput& in, double h, const Vec2& x) {
  std::vector<std::array<Vec2, 2>> features;
  const std::size_t n = in.outer.size();
  for (std::size_t k = 0; k < n; ++k) features.push_back({in.outer[k], in.outer[(k + 1) % n]});
  for (const auto& s : in.segments)
    features.push_back({in.interior_points[std::size_t(s[0]) - n], in.interior_points[std::size_t(s[1]) - n]});
  AllPairs out;
  const double sin_limit = std::sin(kThinAngleDegrees * kPi / 180);
  for (std::size_t i = 0; i < features.size(); ++i)
    for (std::size_t j = i + 1; j < features.size(); ++j) {
      const auto &f = features[i], &g = features[j];
      const double df_x = distance_to_segment(x, f[0], f[1]), dg_x = distance_to_segment(x, g[0], g[1]);
      if (!(df_x < h && dg_x < h)) continue;
      Vec2 df = f[1] - f[0], dg = g[1] - g[0];
      df = df * (1 / length(df));
      dg = dg * (1 / length(dg));
      if (dot(df, dg) < 0) dg = dg * -1.0;
      if (std::abs(cross(df, dg)) >= sin_limit) continue;
      if (cross(df, x - f[0]) * cross(dg, x - g[0]) >= 0) continue;
      const double width = df_x + dg_x;
      // Pairs in (i, j) order: the first of equal width stays.
      if (out.found && width >= out.width) continue;
      const Vec2 d = df + dg;
      out = {true, width, Vec2(-d.y, d.x) * (1 / length(d))};
    }
  return out;
}

TEST(ThinParts, FindAgreesWithAllPairsInADenseFan) {
  // Three fans of 60 segments each, from points near one another to points
  // spread along the unit square's sides: the fans cross, hundreds of
  // features pass within h of most points, and many strips are far
  // narrower than h (as the fan of a many-sided lamp's shadow makes them).
  // No tolerance: the search must find the very pair the oracle does.
  // Checked to fail when the rings are taken as complete one cell too far
  // out (a pair of a feature not yet gathered is missed).
  CdtInput in;
  in.outer = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  const int n = 4;
  const std::array<Vec2, 3> apex{Vec2(0.30, 0.40), Vec2(0.32, 0.41), Vec2(0.31, 0.43)};
  for (const Vec2& a : apex) in.interior_points.push_back(a);
  for (int fan = 0; fan < 3; ++fan)
    for (int k = 0; k < 60; ++k) {
      const double t = (k + 0.5) / 60;
      const Vec2 end = fan == 0 ? Vec2(0.999, 0.05 + 0.9 * t)
                       : fan == 1 ? Vec2(0.05 + 0.9 * t, 0.999)
                                  : Vec2(0.05 + 0.9 * t, 0.001 + 0.01 * t);
      in.segments.push_back({n + fan, n + int(in.interior_points.size())});
      in.interior_points.push_back(end);
    }
  in.max_edge = 0.8;
  const double h = 0.05;
  const ThinParts thin(in, h);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  int found = 0;
  for (int i = 0; i < 2000; ++i) {
    // Half the points near the apices, where the features are densest.
    const Vec2 x = i % 2 == 0 ? Vec2(u(rng), u(rng)) : Vec2(0.25 + 0.15 * u(rng), 0.35 + 0.15 * u(rng));
    const AllPairs expected = all_pairs(in, h, x);
    ThinParts::Strip strip;
    const bool got = thin.find(x, &strip);
    ASSERT_EQ(got, expected.found) << x.x << " " << x.y;
    ASSERT_EQ(thin.contains(x), expected.found) << x.x << " " << x.y;
    if (!got) continue;
    ++found;
    // Exact: the same distances added in the same order, the same pair.
    ASSERT_EQ(strip.width, expected.width) << x.x << " " << x.y;
    ASSERT_EQ(strip.normal.x, expected.normal.x) << x.x << " " << x.y;
    ASSERT_EQ(strip.normal.y, expected.normal.y) << x.x << " " << x.y;
  }
  EXPECT_GT(found, 700);  // the fans make thin parts at many of the points
}

TEST(ThinParts, CrossesAgreesWithEverySegment) {
  // Segments of random clutter against segments up to 0.3 long; the oracle
  // tests every feature (the same closed-segment test). Checked to fail
  // when the walk stops at 0.7 of the segment.
  CdtInput in;
  in.outer = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.01, 0.99), v(-0.02, 0.02);
  for (int k = 0; k < 300; ++k) {
    const Vec2 a(u(rng), u(rng));
    in.interior_points.push_back(a);
    in.interior_points.push_back(a + Vec2(v(rng), v(rng)));
    in.segments.push_back({4 + 2 * k, 5 + 2 * k});
  }
  in.max_edge = 0.8;
  const ThinParts thin(in, 0.05);
  int met = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vec2 a(u(rng), u(rng));
    const Vec2 b = a + Vec2(0.3 * (u(rng) - 0.5), 0.3 * (u(rng) - 0.5));
    bool expected = false;
    for (std::size_t k = 0; k < 4 + in.segments.size(); ++k) {
      const Vec2 g0 = k < 4 ? in.outer[k] : in.interior_points[std::size_t(in.segments[k - 4][0]) - 4];
      const Vec2 g1 = k < 4 ? in.outer[(k + 1) % 4] : in.interior_points[std::size_t(in.segments[k - 4][1]) - 4];
      const Vec2 d = b - a, dg = g1 - g0;
      expected |= cross(d, g0 - a) * cross(d, g1 - a) <= 0 && cross(dg, a - g0) * cross(dg, b - g0) <= 0;
    }
    ASSERT_EQ(thin.crosses(a, b), expected) << a.x << " " << a.y << " " << b.x << " " << b.y;
    met += expected;
  }
  EXPECT_GT(met, 200);
  EXPECT_LT(met, 1800);
}

TEST(RefineOutsideThinParts, MeetsBothBoundsWithoutThinParts) {
  // The input of SegmentsBecomeLabelledEdges: right angles only.
  CdtInput in;
  in.outer = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  in.edge_points = {{{0.5, 0}}, {}, {}, {}};
  in.interior_points = {{0.5, 0.6}, {0.2, 0.3}, {0.8, 0.3}};
  in.segments = {{4, 5}, {6, 7}};
  in.max_edge = 0.1;
  RefinementStats stats;
  const CdtMesh m = refine_outside_thin_parts(in, &stats);
  const Summary sum = summarize(in, m);
  // Sums of a few hundred areas of unit-size coordinates: 1e-12.
  EXPECT_NEAR(sum.area, 1, 1e-12);
  EXPECT_LE(sum.longest, in.max_edge);
  EXPECT_TRUE(m.size_bound_met);
  EXPECT_FALSE(m.refinement_stopped);
  EXPECT_EQ(sum.skinny, 0u);
  EXPECT_EQ(stats.thin_triangles, 0u);
  EXPECT_EQ(stats.refused, 0u);
  EXPECT_GE(m.min_angle_degrees, 20 - 1e-9);  // rounding of atan2
  double seg_length[2] = {0, 0};
  for (const CdtTriangle& t : m.triangles)
    for (int k = 0; k < 3; ++k)
      if (t.segment[k] >= 0)
        seg_length[t.segment[k]] +=
            0.5 * length(m.vertices[t.v[(k + 1) % 3]].p - m.vertices[t.v[k]].p);
  EXPECT_NEAR(seg_length[0], 0.6, 1e-12);  // sums of unit-size lengths
  EXPECT_NEAR(seg_length[1], 0.6, 1e-12);
  std::printf("square with 2 segments: %zu triangles, %zu Steiner points\n", m.triangles.size(),
              stats.steiner_points);
}

// Two parallel segments 0.8 long and 1e-4 apart (a penumbra strip, or the
// shadow strip of a box edge just above the floor), in a unit square.
// Ruppert's refinement fills the strip with elements about as small as it is
// wide; here the strip gets pieces of about max_edge.
TEST(RefineOutsideThinParts, StripBetweenParallelSegmentsIsRefinedForSizeOnly) {
  CdtInput in;
  in.outer = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  in.interior_points = {{0.1, 0.5}, {0.9, 0.5}, {0.1, 0.5001}, {0.9, 0.5001}};
  in.segments = {{4, 5}, {6, 7}};
  in.max_edge = 0.1;
  RefinementStats stats;
  const CdtMesh m = refine_outside_thin_parts(in, &stats);
  const Summary sum = summarize(in, m);
  EXPECT_NEAR(sum.area, 1, 1e-12);  // sums of unit-size areas
  EXPECT_LE(sum.longest, in.max_edge);
  EXPECT_GT(sum.skinny, 0u);
  EXPECT_EQ(sum.skinny_not_thin, 0u);
  EXPECT_EQ(stats.refused, 0u);
  EXPECT_GE(stats.min_angle_outside_thin_parts, 20 - 1e-9);  // rounding of atan2
  const CdtMesh ruppert = mesh_polygon(in);
  std::printf("strip 1e-4 wide: %zu triangles (%zu thin); CGAL's Ruppert refinement: %zu\n",
              m.triangles.size(), stats.thin_triangles, ruppert.triangles.size());
  // The square alone takes about 300; the strip about 2 * 0.8 / 0.07 more.
  EXPECT_LT(m.triangles.size(), 600u);
  EXPECT_GT(ruppert.triangles.size(), 5 * m.triangles.size());
}

// Two segments from one point at 0.066 degrees (a box edge's shadow and a
// light edge's shadow when the box is turned by that much from the light).
TEST(RefineOutsideThinParts, SmallAngleBetweenSegmentsFromOnePoint) {
  const double angle = 0.066 * kPi / 180;
  CdtInput in;
  in.outer = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  in.interior_points = {
      {0.2, 0.3}, {0.9, 0.3}, {0.2 + 0.7 * std::cos(angle), 0.3 + 0.7 * std::sin(angle)}};
  in.segments = {{4, 5}, {4, 6}};
  in.max_edge = 0.1;
  RefinementStats stats;
  const CdtMesh m = refine_outside_thin_parts(in, &stats);
  const Summary sum = summarize(in, m);
  EXPECT_NEAR(sum.area, 1, 1e-12);  // sums of unit-size areas
  EXPECT_LE(sum.longest, in.max_edge);
  EXPECT_EQ(sum.skinny_not_thin, 0u);
  EXPECT_EQ(stats.refused, 0u);
  EXPECT_FALSE(m.refinement_stopped);
  std::printf("segments at 0.066 degrees: %zu triangles, %zu Steiner points\n", m.triangles.size(),
              stats.steiner_points);
  EXPECT_LT(m.triangles.size(), 600u);
}

// A boundary edge whose points lie off the line by an ulp, alternately to
// either side, as points mapped from world to frame coordinates do, with a
// segment running close to it. The faces of three consecutive boundary
// points are flat to rounding where they are triangles at all; splitting the
// boundary next to them must neither invert them nor go on without end.
TEST(RefineOutsideThinParts, BoundaryPointsOffTheLineByAnUlp) {
  CdtInput in;
  in.outer = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  in.edge_points.resize(4);
  for (int i = 1; i < 64; ++i) in.edge_points[0].push_back({i / 64.0, (i % 2 ? 1 : -1) * 1e-17});
  in.interior_points = {{0.3, 0.0002}, {0.7, 0.0002}};  // a segment close to that edge
  in.segments = {{67, 68}};
  in.max_edge = 0.1;
  in.min_edge_length = 1e-13;
  RefinementStats stats;
  const CdtMesh m = refine_outside_thin_parts(in, &stats);
  const Summary sum = summarize(in, m);
  EXPECT_NEAR(sum.area, 1, 1e-12);  // sums of unit-size areas
  EXPECT_LE(sum.longest, in.max_edge);
  EXPECT_EQ(stats.refused, 0u);
  EXPECT_EQ(stats.skinny_elsewhere, 0u);
  std::printf("boundary off by an ulp: %zu triangles, %zu flat, %zu thin\n", m.triangles.size(),
              stats.flat_triangles, stats.thin_triangles);
  EXPECT_LT(m.triangles.size(), 800u);
}

// Layers across a strip (cdt.h, kStripLayerExponent). A penumbra-like light
// on a unit square: 0 below a strip 3 mm wide, V above it, and across it the
// parabola V (2 t - t^2) (t from 0 to 1 across; a kink at the lower side,
// C1 at the upper), the light of a distant source past a straight edge. The
// strip's sides are segments, so every element lies on one piece of it and
// the light is a polynomial of degree at most 2 there: the L2 error of its
// linear interpolant on the mesh is computed exactly by a degree-5 rule
// (Dunavant's 7 points; the squared error has degree 4). The oracle is the
// closed form, not the mesher.
namespace layers {

constexpr double kW = 0.003, kV = 1;
double light(const Vec2& p) {
  const double t = std::clamp((p.y - 0.5) / kW, 0.0, 1.0);
  return kV * (2 * t - t * t);
}

double interpolation_error(const CdtMesh& m) {
  // Dunavant's degree-5 rule: barycentric points and weights (summing to 1).
  const double a1 = 0.059715871789770, b1 = 0.470142064105115;
  const double a2 = 0.797426985353087, b2 = 0.101286507323456;
  const double w0 = 0.225, w1 = 0.132394152788506, w2 = 0.125939180544827;
  const std::vector<std::array<double, 4>> rule = {
      {1.0 / 3, 1.0 / 3, 1.0 / 3, w0}, {a1, b1, b1, w1}, {b1, a1, b1, w1}, {b1, b1, a1, w1},
      {a2, b2, b2, w2},                {b2, a2, b2, w2}, {b2, b2, a2, w2}};
  double sum = 0;
  for (const CdtTriangle& t : m.triangles) {
    const Vec2 p[3] = {m.vertices[t.v[0]].p, m.vertices[t.v[1]].p, m.vertices[t.v[2]].p};
    const double f[3] = {light(p[0]), light(p[1]), light(p[2])};
    const double area = 0.5 * cross(p[1] - p[0], p[2] - p[0]);
    for (const auto& r : rule) {
      const Vec2 x = p[0] * r[0] + p[1] * r[1] + p[2] * r[2];
      const double e = light(x) - (f[0] * r[0] + f[1] * r[1] + f[2] * r[2]);
      sum += r[3] * area * e * e;
    }
  }
  return std::sqrt(sum);
}

CdtInput strip_input(double max_edge, bool with_light) {
  CdtInput in;
  in.outer = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  // The strip's sides reach the boundary, so that it ends nowhere inside.
  in.edge_points = {{}, {{1, 0.5}, {1, 0.5 + kW}}, {}, {{0, 0.5 + kW}, {0, 0.5}}};
  in.segments = {{4, 7}, {5, 6}};
  in.max_edge = max_edge;
  if (with_light) in.light = light;
  return in;
}

}  // namespace layers

TEST(RefineOutsideThinParts, LayersAcrossAStripMakeLinearInterpolationConverge) {
  std::vector<double> with, without;
  std::vector<std::size_t> count;
  for (const double h : {0.1, 0.05, 0.025}) {
    RefinementStats stats;
    const CdtMesh lit = refine_outside_thin_parts(layers::strip_input(h, true), &stats);
    const CdtMesh dark = refine_outside_thin_parts(layers::strip_input(h, false));
    const Summary sum = summarize(layers::strip_input(h, true), lit);
    EXPECT_NEAR(sum.area, 1, 1e-12);  // sums of unit-size areas
    EXPECT_LE(sum.longest, h);
    EXPECT_EQ(stats.refused, 0u);
    EXPECT_EQ(stats.skinny_elsewhere, 0u);
    EXPECT_FALSE(lit.refinement_stopped);
    EXPECT_GT(stats.layer_rows, 0u);
    with.push_back(layers::interpolation_error(lit));
    without.push_back(layers::interpolation_error(dark));
    count.push_back(lit.triangles.size());
    std::printf("max_edge %g: %zu triangles (%zu layer points, %zu rows), error %.3g; without "
                "layers %zu triangles, error %.3g\n",
                h, lit.triangles.size(), stats.layer_points, stats.layer_rows, with.back(),
                dark.triangles.size(), without.back());
  }
  for (std::size_t k = 1; k < with.size(); ++k) {
    // k layers miss bend / k^2 and k doubles with each halving (1.5, 3.0,
    // 6.1 wanted, rounded up to 2, 4, 7): the error falls about 4x, 3x.
    // 2.5x: well clear of no convergence, below what the rounding allows.
    EXPECT_GT(with[k - 1] / with[k], 2.5) << "halving " << k;
    // Without layers the strip stays one triangle across: its error does
    // not move (to 5%: the triangles along it change).
    EXPECT_NEAR(without[k] / without[k - 1], 1, 0.05) << "halving " << k;
    // The cost: the face's elements grow 4x per halving, the strip's 2x
    // along times 2x across; within 5x.
    EXPECT_LT(double(count[k]) / double(count[k - 1]), 5.0);
  }
  EXPECT_LT(with.back(), without.back() / 20);
}

TEST(RefineOutsideThinParts, NoLayersWhereTheLightIsLinearAcrossTheStrip) {
  // The same strip under a light linear in y everywhere: no column bends,
  // so no layer, and linear elements are exact.
  CdtInput in = layers::strip_input(0.05, true);
  in.light = [](const Vec2& p) { return 0.2 + p.y; };
  RefinementStats stats;
  const CdtMesh m = refine_outside_thin_parts(in, &stats);
  EXPECT_EQ(stats.layer_points, 0u);
  const CdtMesh dark = refine_outside_thin_parts(layers::strip_input(0.05, false));
  EXPECT_EQ(m.triangles.size(), dark.triangles.size());
}

TEST(RefineOutsideThinParts, Deterministic) {
  CdtInput in;
  in.outer = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  in.interior_points = {{0.1, 0.1}, {1.9, 0.2}, {0.1, 0.11}, {1.5, 0.9}, {0.5, 1.9}, {0.3, 0.2}};
  in.segments = {{6, 7}, {6, 8}, {8, 9}, {10, 11}, {11, 7}};
  in.max_edge = 0.07;
  const CdtMesh a = refine_outside_thin_parts(in), b = refine_outside_thin_parts(in);
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  for (std::size_t i = 0; i < a.vertices.size(); ++i)
    EXPECT_TRUE(a.vertices[i].p == b.vertices[i].p);
  for (std::size_t i = 0; i < a.triangles.size(); ++i) {
    EXPECT_EQ(a.triangles[i].v, b.triangles[i].v);
    EXPECT_EQ(a.triangles[i].segment, b.triangles[i].segment);
  }
}

TEST(RefineOutsideThinParts, BudgetStopsRefinement) {
  CdtInput in;
  in.outer = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  in.max_edge = 0.01;  // about 20,000 triangles
  in.max_steiner_points = 100;
  RefinementStats stats;
  const CdtMesh m = refine_outside_thin_parts(in, &stats);
  EXPECT_TRUE(m.refinement_stopped);
  EXPECT_FALSE(m.size_bound_met);
  EXPECT_LE(stats.steiner_points, 100u);
}

}  // namespace
}  // namespace penumbra::mesh
