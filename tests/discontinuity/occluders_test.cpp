// Which occluder edges make wedges (silhouettes), point-light shadows, and
// the culling of occluders that cannot matter.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <set>
#include <tuple>
#include <vector>

#include "discontinuity/critical.h"
#include "support/scenes.h"

namespace penumbra::discontinuity {
namespace {

using scene::Scene;

Vec3 world(const Scene& s, int face, const Vec2& p) {
  return s.faces[std::size_t(face)].frame.to_world(p);
}

// An unordered pair of points, rounded, as a set key for edges.
using EdgeKey = std::tuple<double, double, double, double, double, double>;
EdgeKey edge_key(Vec3 a, Vec3 b) {
  auto r = [](double x) { return std::round(x * 1e9) / 1e9; };
  if (std::make_tuple(a.x, a.y, a.z) > std::make_tuple(b.x, b.y, b.z)) std::swap(a, b);
  return {r(a.x), r(a.y), r(a.z), r(b.x), r(b.y), r(b.z)};
}

// A closed box (outward faces, object 1) floating over a floor, lit by one
// point light.
struct BoxScene {
  Scene scene;
  int floor = -1, first_box_face = -1;
};
BoxScene make_box_scene(const Vec3& light) {
  BoxScene b;
  const int white = test::add_material(b.scene, "white", Rgb::all(0.5));
  b.floor = test::add_rect_z(b.scene, -4, 4, -4, 4, 0, true, white, 0);
  b.first_box_face = int(b.scene.faces.size());
  test::add_box(b.scene, {-0.2, -0.2, 0.8}, {0.2, 0.2, 1.2}, false, white, 1);
  b.scene.point_lights.push_back({light, Rgb::all(1), "test light"});
  return b;
}

// The silhouette edges of the box seen from `light`, found independently:
// the edges between a face that faces the light and one that does not.
std::set<EdgeKey> expected_silhouette(const BoxScene& b, const Vec3& light) {
  std::set<EdgeKey> out;
  std::vector<std::pair<EdgeKey, bool>> edges;  // (edge, its face faces the light)
  for (int f = b.first_box_face; f < b.first_box_face + 6; ++f) {
    const scene::Face& face = b.scene.faces[std::size_t(f)];
    const bool lit = dot(light - face.vertices[0], face.normal) > 0;
    for (std::size_t k = 0; k < 4; ++k)
      edges.push_back({edge_key(face.vertices[k], face.vertices[(k + 1) % 4]), lit});
  }
  for (std::size_t i = 0; i < edges.size(); ++i)
    for (std::size_t j = i + 1; j < edges.size(); ++j)
      if (edges[i].first == edges[j].first && edges[i].second != edges[j].second)
        out.insert(edges[i].first);
  return out;
}

TEST(Silhouette, ClosedBoxMakesWedgesOnlyFromItsSilhouetteEdges) {
  struct Case {
    Vec3 light;
    std::size_t silhouette;  // seen from the light: 3 faces -> 6 edges, 1 face -> 4
  };
  for (const Case& c : {Case{{1.0, 0.7, 3.0}, 6}, Case{{0.05, -0.03, 3.0}, 4}}) {
    const BoxScene b = make_box_scene(c.light);
    CriticalStats stats;
    const auto segs = critical_segments(b.scene, {}, &stats);
    const auto expected = expected_silhouette(b, c.light);
    ASSERT_EQ(expected.size(), c.silhouette);
    std::set<EdgeKey> generators;
    for (const CriticalSegment& s : segs) {
      EXPECT_EQ(s.degree, 0);
      EXPECT_EQ(s.face, b.floor) << "the box's shadow falls on the floor only";
      ASSERT_GE(s.occluder, b.first_box_face);
      const scene::Face& o = b.scene.faces[std::size_t(s.occluder)];
      generators.insert(
          edge_key(o.vertices[std::size_t(s.edge)], o.vertices[std::size_t(s.edge + 1) % 4]));
    }
    EXPECT_EQ(generators, expected);
    // One shadow edge per silhouette edge (the outline of the projection).
    EXPECT_EQ(segs.size(), c.silhouette);
    // Wedges: the box's silhouette edges, plus the floor's 4 edges (a
    // one-face edge is always a silhouette edge; those wedges leave the
    // scene and find nothing).
    EXPECT_EQ(stats.wedges, c.silhouette + 4);
  }
}

TEST(PointLight, SquareOccluderCastsExactlyItsProjection) {
  Scene s;
  const int white = test::add_material(s, "white", Rgb::all(0.5));
  const int floor = test::add_rect_z(s, -3, 3, -3, 3, 0, true, white, 0);
  const int square = test::add_rect_z(s, -0.25, 0.25, -0.25, 0.25, 1, true, white, 1);
  const Vec3 light{0.1, -0.05, 2.0};
  s.point_lights.push_back({light, Rgb::all(5), "test light"});
  const auto segs = critical_segments(s, {});
  ASSERT_EQ(segs.size(), 4u);
  std::set<EdgeKey> expected, got;
  const auto& sq = s.faces[std::size_t(square)].vertices;
  auto project = [&](const Vec3& o) { return light + (o - light) * (light.z / (light.z - o.z)); };
  for (std::size_t k = 0; k < 4; ++k)
    expected.insert(edge_key(project(sq[k]), project(sq[(k + 1) % 4])));
  for (const CriticalSegment& c : segs) {
    EXPECT_EQ(c.degree, 0);
    EXPECT_EQ(c.kind, CurveKind::kEV);
    EXPECT_EQ(c.emitter, -1);
    EXPECT_EQ(c.face, floor);
    EXPECT_EQ(c.occluder, square);
    // edge_key rounds to 1e-9 (of a scene of diameter ~8.5): the projected
    // corners are computed by one plane intersection in doubles (~1e-15).
    got.insert(edge_key(world(s, c.face, c.a), world(s, c.face, c.b)));
  }
  EXPECT_EQ(got, expected);
}

// An area light facing down, a floor and an occluder below it, and a box
// above it (behind the emitter's plane): the box can shadow nothing.
TEST(Culling, FacesBehindTheEmitterGenerateNothing) {
  Scene s;
  const int white = test::add_material(s, "white", Rgb::all(0.5));
  const int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(10));
  test::add_rect_z(s, -3, 3, -3, 3, 0, true, white, 0);
  test::add_rect_z(s, -0.3, 0.2, -0.2, 0.3, 1, true, white, 1);
  const int light = test::add_rect_z(s, -0.1, 0.1, -0.1, 0.1, 2, false, lamp, 2);
  const int first_box = int(s.faces.size());
  test::add_box(s, {-0.5, -0.5, 2.5}, {0.5, 0.5, 3.0}, false, white, 3);
  CriticalStats stats;
  const auto segs = critical_segments(s, {}, &stats);
  ASSERT_FALSE(segs.empty());
  for (const CriticalSegment& c : segs) {
    EXPECT_LT(c.occluder, first_box);
    EXPECT_LT(c.face, first_box) << "nothing reaches behind the emitter";
    EXPECT_EQ(c.emitter, light);
  }
  // Candidates: the floor and the occluder only (the box is behind the
  // emitter's plane, the emitter is not its own occluder).
  EXPECT_EQ(stats.candidate_pairs, 2u);
}

// N x N small boxes (open at the bottom) on a unit floor, under one small
// area light. The boxes shrink as N grows, so each casts a shadow a fixed
// number of box spacings long: the faces a wedge visits must stay bounded.
TEST(Culling, FaceVisitsPerWedgeStayBoundedAsTheSceneGrows) {
  std::vector<double> per_wedge;
  for (int n : {4, 8, 16, 32}) {
    Scene s;
    const int white = test::add_material(s, "white", Rgb::all(0.5));
    const int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(10));
    test::add_rect_z(s, 0, 1, 0, 1, 0, true, white, 0);
    test::add_rect_z(s, 0.45, 0.55, 0.45, 0.55, 1, false, lamp, 1);
    const double pitch = 1.0 / n, size = 0.4 * pitch;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const double x = (i + 0.3) * pitch, y = (j + 0.3) * pitch;
        const int before = int(s.faces.size());
        test::add_box(s, {x, y, 0}, {x + size, y + size, size}, false, white, 2 + i * n + j);
        s.faces.erase(s.faces.begin() + before);  // the bottom face (z = 0)
      }
    CriticalStats stats;
    const auto segs = critical_segments(s, {}, &stats);
    const double ratio = double(stats.face_visits) / double(stats.wedges);
    per_wedge.push_back(ratio);
    std::cout << "[ culling  ] N = " << n << " x " << n << ": " << s.faces.size() << " faces, "
              << stats.wedges << " wedges, " << stats.face_visits << " face visits (" << ratio
              << " per wedge), " << segs.size() << " segments, " << stats.seconds << " s\n";
  }
  // Bounded: from 16 to 1024 boxes the visits per wedge may not double (an
  // all-faces pass would grow 64-fold).
  EXPECT_LT(per_wedge.back(), 2 * per_wedge.front());
  EXPECT_LT(per_wedge.back(), 20);
}

// Significance: a small occluder far below a small light (its shadow can take
// away at most A / (pi h^2) of the light's peak factor) is dropped at T = 0.05,
// a near one is kept; T = 0 keeps both.
TEST(Significance, DropsPairsWhoseBoundIsBelowTheThreshold) {
  Scene s;
  const int white = test::add_material(s, "white", Rgb::all(0.5));
  const int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(10));
  test::add_rect_z(s, -20, 20, -20, 20, 0, true, white, 0);
  test::add_rect_z(s, -0.05, 0.05, -0.05, 0.05, 10, false, lamp, 1);
  // Near: 0.1 below the light; far: 9.9 below it (0.1 above the floor).
  const int near = test::add_rect_z(s, 0.1, 0.2, -0.05, 0.05, 9.9, true, white, 2);
  const int far = test::add_rect_z(s, 1.0, 1.1, -0.05, 0.05, 0.1, true, white, 3);
  CriticalStats all_stats, cut_stats;
  const auto all = critical_segments(s, {}, &all_stats);
  CriticalOptions options;
  options.significance = 0.05;
  const auto cut = critical_segments(s, options, &cut_stats);
  auto from = [](const std::vector<CriticalSegment>& v, int occ) {
    return std::count_if(v.begin(), v.end(),
                         [&](const CriticalSegment& c) { return c.occluder == occ; });
  };
  EXPECT_GT(from(all, near), 0);
  EXPECT_GT(from(all, far), 0);
  EXPECT_EQ(from(cut, near), from(all, near));
  EXPECT_EQ(from(cut, far), 0);
  EXPECT_EQ(all_stats.culled_pairs, 0u);
  // The far occluder and the floor (whose least height is 10 as well).
  EXPECT_EQ(cut_stats.culled_pairs, 2u);
  EXPECT_EQ(cut_stats.candidate_pairs, 3u);
}

}  // namespace
}  // namespace penumbra::discontinuity
