// A brute-force oracle for every critical segment: at points along it, the
// line to the light through the segment's generator really meets the
// generator, and nothing in the whole scene (every face, no culling) blocks
// that line between the light and the receiver.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "discontinuity/critical.h"
#include "geometry/polygon.h"
#include "scene/scene.h"
#include "support/scenes.h"

namespace penumbra::discontinuity {
namespace {

using scene::Scene;

// True if the segment from p to q crosses the inside of a face (away from
// its boundary by more than `margin`), ignoring crossings within `margin` of
// any point in `ignore` (the segment's ends and the generator it grazes).
// With `grazes`, a face whose plane holds both p and q within `margin` is
// grazed, not crossed.
bool blocked(const Scene& s, const Vec3& p, const Vec3& q, const std::vector<Vec3>& ignore,
             double margin, int* by = nullptr, bool grazes = false) {
  for (std::size_t f = 0; f < s.faces.size(); ++f) {
    const scene::Face& face = s.faces[f];
    const double hp = face.frame.height(p), hq = face.frame.height(q);
    if ((hp > 0) == (hq > 0) || hp == hq) continue;
    if (grazes && std::abs(hp) <= margin && std::abs(hq) <= margin) continue;
    const Vec3 x = p + (q - p) * (hp / (hp - hq));
    bool near = false;
    for (const Vec3& g : ignore) near = near || length(x - g) <= margin;
    if (near) continue;
    const Vec2 l = face.frame.to_local(x);
    if (point_in_polygon(face.local, l) && distance_to_boundary(face.local, l) > margin) {
      if (by) *by = int(f);
      return true;
    }
  }
  return false;
}

// Closest points of lines a + t (b - a) and c + u (d - c): returns t, u.
void closest(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, double& t, double& u) {
  const Vec3 r = b - a, s = d - c, w = a - c;
  const double aa = dot(r, r), bb = dot(r, s), cc = dot(s, s), dd = dot(r, w), ee = dot(s, w);
  const double den = aa * cc - bb * bb;
  t = (bb * ee - cc * dd) / den;
  u = (aa * ee - bb * dd) / den;
}

// An EEE segment (eee.h) at its two ends, which are exact points of the
// curve (the chords between them are within the deviation bound of it,
// which eee_test.cpp checks): the line through x meeting the lines of
// occluder edges a and b (the intersection of the planes (x, a) and (x, b))
// meets the emitter edge, touches a and b within their segments in the
// order emitter, a, b, receiver, and nothing blocks it.
int validate_eee(const Scene& s, const CriticalSegment& c, const std::string& what, double tol,
                 double margin) {
  int checked = 0;
  const scene::Face& r = s.faces[std::size_t(c.face)];
  const scene::Face& e = s.faces[std::size_t(c.emitter)];
  const scene::Face& fa = s.faces[std::size_t(c.occluder)];
  const scene::Face& fb = s.faces[std::size_t(c.occluder2)];
  auto vertex = [](const scene::Face& f, int k) { return f.vertices[std::size_t(k) % f.vertices.size()]; };
  const Vec3 e0 = vertex(e, c.emitter_edge), e1 = vertex(e, c.emitter_edge + 1);
  const Vec3 a0 = vertex(fa, c.edge), a1 = vertex(fa, c.edge + 1);
  const Vec3 b0 = vertex(fb, c.edge2), b1 = vertex(fb, c.edge2 + 1);
  for (const Vec2& end : {c.a, c.b}) {
    const Vec3 x = r.frame.to_world(end);
    const Vec3 na = cross(a1 - a0, a0 - x), nb = cross(b1 - b0, b0 - x);
    const Vec3 d = cross(na, nb);
    // An end on the line of a or b, within tol (the foot of an edge standing
    // on the receiver, where the curve ends): every line through it meets
    // that edge, and the test has no line to check.
    if (length(na) <= tol * length(a1 - a0) || length(nb) <= tol * length(b1 - b0)) continue;
    double t, u;
    closest(x, x + d, e0, e1, t, u);
    const Vec3 light = e0 + (e1 - e0) * u;
    EXPECT_LE(length(x + d * t - light), tol) << what << ": EEE line misses its emitter edge";
    EXPECT_GE(u, -1e-7) << what;
    EXPECT_LE(u, 1 + 1e-7) << what;
    // Along x -> light (0 at x, 1 at the light): b, then a.
    double ta, ua, tb, ub;
    closest(x, light, a0, a1, ta, ua);
    closest(x, light, b0, b1, tb, ub);
    EXPECT_LE(length(x + (light - x) * ta - (a0 + (a1 - a0) * ua)), tol) << what << ": EEE line misses a";
    EXPECT_LE(length(x + (light - x) * tb - (b0 + (b1 - b0) * ub)), tol) << what << ": EEE line misses b";
    for (double v : {ua, ub}) {
      EXPECT_GE(v, -1e-7) << what;
      EXPECT_LE(v, 1 + 1e-7) << what;
    }
    EXPECT_GT(tb, 0) << what;
    EXPECT_GT(ta, tb) << what << ": EEE occluder edges out of order";
    EXPECT_LT(ta, 1) << what;
    EXPECT_GT(dot(light - x, r.normal), 0) << what << ": light behind the receiver";
    int by = -1;
    // Where the curve ends because b (or a) stops being a silhouette edge,
    // the line lies in the plane of one of its faces: a graze.
    EXPECT_FALSE(blocked(s, x, light, {x, light, x + (light - x) * ta, x + (light - x) * tb}, margin, &by, true))
        << what << ": EEE segment on face " << c.face << " is blocked by face " << by << " at " << x;
    ++checked;
  }
  return checked;
}

void validate(const Scene& s, const std::string& what) {
  const auto segs = critical_segments(s, {});
  ASSERT_FALSE(segs.empty()) << what;
  const double L = s.diameter();
  // Geometric agreement within 1e-7 L: the oracle recomputes each line from
  // the segment's face-local end points (rounding ~1e-15 L) and intersects
  // lines at angles that can be small, losing a few more digits.
  const double tol = 1e-7 * L;
  // Blockers must cross by more than 1e-6 L: a critical line may graze other
  // geometry at other places than its generator (coincident wedges), and a
  // graze is not a block.
  const double margin = 1e-6 * L;
  int checked = 0;
  for (const CriticalSegment& c : segs) {
    if (c.degree == 1) continue;  // a union of coincident wedges; fig. 6 tests them
    // Contact curves are no light's event (contact_test.cpp checks them).
    if (c.kind == CurveKind::kContact) continue;
    const scene::Face& r = s.faces[std::size_t(c.face)];
    const scene::Face& o = s.faces[std::size_t(c.occluder)];
    if (c.kind == CurveKind::kEEE) {
      checked += validate_eee(s, c, what, tol, margin);
      continue;
    }
    for (double f : {0.25, 0.5, 0.75}) {
      const Vec3 x = r.frame.to_world(c.a + (c.b - c.a) * f);
      Vec3 light, grazed;
      if (c.kind == CurveKind::kEV) {
        light = c.emitter >= 0 ? s.faces[std::size_t(c.emitter)].vertices[std::size_t(c.vertex)]
                               : s.point_lights[std::size_t(-1 - c.emitter)].position;
        const Vec3 e0 = o.vertices[std::size_t(c.edge)];
        const Vec3 e1 = o.vertices[std::size_t(c.edge + 1) % o.vertices.size()];
        double t, u;
        closest(x, light, e0, e1, t, u);
        grazed = e0 + (e1 - e0) * u;
        EXPECT_LE(length(x + (light - x) * t - grazed), tol) << what << ": EV line misses its edge";
        EXPECT_GE(u, -1e-7) << what;
        EXPECT_LE(u, 1 + 1e-7) << what;
        EXPECT_GT(t, 0) << what;
        EXPECT_LT(t, 1) << what << ": the edge is not between light and receiver";
      } else {
        const scene::Face& e = s.faces[std::size_t(c.emitter)];
        grazed = o.vertices[std::size_t(c.vertex)];
        const Vec3 e0 = e.vertices[std::size_t(c.edge)];
        const Vec3 e1 = e.vertices[std::size_t(c.edge + 1) % e.vertices.size()];
        double t, u;
        closest(x, grazed, e0, e1, t, u);
        light = e0 + (e1 - e0) * u;
        EXPECT_LE(length(x + (grazed - x) * t - light), tol) << what << ": VE line misses its edge";
        EXPECT_GE(u, -1e-7) << what;
        EXPECT_LE(u, 1 + 1e-7) << what;
        EXPECT_GT(t, 1) << what << ": the vertex is not between light and receiver";
      }
      EXPECT_GT(dot(light - x, r.normal), 0) << what << ": light behind the receiver";
      int by = -1;
      EXPECT_FALSE(blocked(s, x, light, {x, light, grazed}, margin, &by))
          << what << ": segment on face " << c.face << " (kind " << int(c.kind) << ", occluder "
          << c.occluder << ") is blocked by face " << by << " at " << x;
      ++checked;
    }
  }
  EXPECT_GT(checked, 0);
}

TEST(Validation, EverySegmentIsAnUnblockedEventInTheCornellBox) {
  validate(scene::load_scene(std::string(PENUMBRA_SOURCE_DIR) + "/scenes/cornell_box.json"),
           "cornell box");
}

TEST(Validation, EverySegmentIsAnUnblockedEventAmongBoxes) {
  Scene s;
  const int white = test::add_material(s, "white", Rgb::all(0.5));
  const int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(10));
  test::add_rect_z(s, -2, 2, -2, 2, 0, true, white, 0);
  test::add_face(s, {{0.3, 0.1, 2}, {-0.2, -0.2, 2.05}, {-0.1, 0.3, 2.1}}, lamp, 1);
  s.point_lights.push_back({{0.9, -0.6, 1.7}, Rgb::all(2), "test light"});
  // Boxes at several heights, some floating, some touching, some overlapping
  // in their shadows; a closed box and open ones.
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 3; ++j) {
      const double x = -0.9 + 0.5 * i + 0.07 * j, y = -0.8 + 0.55 * j + 0.03 * i;
      const double z0 = (i + j) % 2 ? 0.0 : 0.2 + 0.1 * i;
      test::add_box(s, {x, y, z0}, {x + 0.25, y + 0.2, z0 + 0.3 + 0.1 * j}, false, white,
                    10 + 3 * i + j);
    }
  validate(s, "boxes");
}

TEST(Validation, EverySegmentIsAnUnblockedEventInTheDegenerateCases) {
  for (const char* name : {"occluder_touching_receiver", "occluder_edge_on", "coplanar_overlapping",
                           "light_touching_wall", "occluder_crossing_emitter_plane"})
    validate(scene::load_scene(std::string(PENUMBRA_SOURCE_DIR) + "/tests/data/discontinuity/" +
                               name + ".json"),
             name);
}

// Random scenes (fixed seeds): floating and standing boxes, tilted quads and
// triangles, one or two area lights of 3 to 5 vertices and a point light.
Scene random_scene(unsigned seed, bool floating = false) {
  std::mt19937_64 rng(seed);
  auto u = [&](double a, double b) { return a + (b - a) * double(rng() >> 11) * 0x1.0p-53; };
  Scene s;
  const int white = test::add_material(s, "white", Rgb::all(0.5));
  const int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(10));
  test::add_rect_z(s, -2, 2, -2, 2, 0, true, white, 0);
  int object = 1;
  const int lights = 1 + int(rng() % 2);
  for (int l = 0; l < lights; ++l) {
    const int n = 3 + int(rng() % 3);
    const Vec3 c{u(-0.5, 0.5), u(-0.5, 0.5), u(1.6, 2.2)};
    const double r = u(0.05, 0.3), phase = u(0, 2 * kPi), tilt = u(-0.2, 0.2);
    std::vector<Vec3> v;
    for (int k = 0; k < n; ++k) {  // regular polygon facing down (clockwise from above)
      const double a = phase - 2 * kPi * k / n;
      v.push_back(c + Vec3{r * std::cos(a), r * std::sin(a), tilt * r * std::cos(a)});
    }
    test::add_face(s, v, lamp, object++);
  }
  s.point_lights.push_back({{u(-1, 1), u(-1, 1), u(1.2, 1.8)}, Rgb::all(2), "test light"});
  const int boxes = 3 + int(rng() % 5);
  for (int b = 0; b < boxes; ++b) {
    const Vec3 lo{u(-1.2, 1.0), u(-1.2, 1.0), rng() % 2 && !floating ? 0.0 : u(0.05, 0.8)};
    const Vec3 hi = lo + Vec3{u(0.05, 0.4), u(0.05, 0.4), u(0.05, 0.5)};
    test::add_box(s, lo, hi, false, white, object++);
  }
  const int quads = int(rng() % 4);
  for (int q = 0; q < quads; ++q) {
    const Vec3 c{u(-1, 1), u(-1, 1), u(0.3, 1.3)};
    const Vec3 a{u(-0.3, 0.3), u(-0.3, 0.3), u(-0.2, 0.2)},
        b{u(-0.3, 0.3), u(-0.3, 0.3), u(-0.2, 0.2)};
    if (length(cross(a, b)) < 1e-3) continue;
    if (rng() % 2)
      test::add_face(s, {c, c + a, c + a + b, c + b}, white, object++);
    else
      test::add_face(s, {c, c + a, c + b}, white, object++);
  }
  return s;
}

TEST(Validation, EverySegmentIsAnUnblockedEventInRandomScenes) {
  for (unsigned seed = 1; seed <= 100; ++seed)
    validate(random_scene(seed), "random scene " + std::to_string(seed));
}

bool segments_cross(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double d1 = cross(b - a, c - a), d2 = cross(b - a, d - a);
  const double d3 = cross(d - c, a - c), d4 = cross(d - c, b - c);
  return ((d1 >= 0) != (d2 >= 0)) && ((d3 >= 0) != (d4 >= 0));
}

// Completeness: the visibility of a light vertex from a receiver point
// changes exactly across the EV critical lines of that vertex. On an n x n
// grid over the floor (a z = 0 square), every pair of neighbouring points
// that disagree (found by brute force, every face tested) must be separated
// by an EV segment of that vertex (or a degree-1 segment of that emitter,
// which unites EV wedges). Occluders must float above the floor: where they
// touch it, visibility also changes across their contact curves (contact.h),
// which this test does not look for.
// Returns the number of visibility changes seen.
int expect_complete(const Scene& s, int floor, int n, const std::string& what) {
  const auto segs = critical_segments(s, {});
  const Frame& frame = s.faces[std::size_t(floor)].frame;
  const Bounds3 fb = polygon_bounds(s.faces[std::size_t(floor)].vertices);
  // Grid over the floor's middle 95%, so no grid point is on its boundary.
  const Vec3 lo = fb.lo + fb.diagonal() * 0.025, size = fb.diagonal() * 0.95;
  auto grid = [&](int i, int j) {
    return Vec3{lo.x + size.x * i / (n - 1), lo.y + size.y * j / (n - 1), 0};
  };
  struct Light {
    int emitter, vertex;
    Vec3 p;
  };
  std::vector<Light> lights;
  for (std::size_t f = 0; f < s.faces.size(); ++f)
    if (s.material_of(int(f)).emits())
      for (std::size_t k = 0; k < s.faces[f].vertices.size(); ++k)
        lights.push_back({int(f), int(k), s.faces[f].vertices[k]});
  for (std::size_t l = 0; l < s.point_lights.size(); ++l)
    lights.push_back({-1 - int(l), 0, s.point_lights[l].position});
  int changes = 0;
  for (const Light& l : lights) {
    std::vector<std::pair<Vec2, Vec2>> lines;
    for (const CriticalSegment& c : segs)
      if (c.face == floor && c.emitter == l.emitter &&
          ((c.kind == CurveKind::kEV && c.vertex == l.vertex) || c.degree == 1))
        lines.push_back({c.a, c.b});
    std::vector<char> lit(std::size_t(n * n));
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const Vec3 x = grid(i, j);
        // 1e-9 L: enough to ignore the floor at x itself (rounding), far
        // below the grid spacing. A polygon light emits to its front only.
        const bool front = l.emitter < 0 || s.faces[std::size_t(l.emitter)].frame.height(x) > 0;
        lit[std::size_t(i * n + j)] = front && !blocked(s, x, l.p, {x, l.p}, 1e-9 * s.diameter());
      }
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < 2; ++k) {
          const int i2 = i + (k == 0), j2 = j + (k == 1);
          if (i2 >= n || j2 >= n) continue;
          if (lit[std::size_t(i * n + j)] == lit[std::size_t(i2 * n + j2)]) continue;
          ++changes;
          const Vec2 a = frame.to_local(grid(i, j)), b = frame.to_local(grid(i2, j2));
          bool crossed = false;
          for (const auto& line : lines)
            crossed = crossed || segments_cross(a, b, line.first, line.second);
          EXPECT_TRUE(crossed) << what << ": visibility of light " << l.emitter << " vertex "
                               << l.vertex << " changes between " << grid(i, j) << " and "
                               << grid(i2, j2) << " with no EV segment between them";
        }
  }
  return changes;
}

TEST(Validation, VertexVisibilityChangesOnlyAcrossItsEVSegments) {
  Scene s;
  const int white = test::add_material(s, "white", Rgb::all(0.5));
  const int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(10));
  const int floor = test::add_rect_z(s, -2, 2, -2, 2, 0, true, white, 0);
  test::add_face(s, {{0.3, 0.1, 2}, {-0.2, -0.2, 2.05}, {-0.1, 0.3, 2.1}}, lamp, 1);
  s.point_lights.push_back({{0.9, -0.6, 1.7}, Rgb::all(2), "test light"});
  test::add_box(s, {-0.5, -0.4, 0.3}, {-0.1, 0.1, 0.6}, false, white, 2);
  test::add_box(s, {0.2, -0.1, 0.5}, {0.5, 0.5, 0.9}, false, white, 3);
  test::add_box(s, {-0.3, 0.4, 1.0}, {0.1, 0.6, 1.1}, false, white, 4);
  test::add_rect_z(s, -0.9, -0.6, -0.9, -0.5, 0.7, true, white, 5);  // a one-sided quad
  EXPECT_GT(expect_complete(s, floor, 160, "boxes"), 400);           // the test sees real shadows
}

TEST(Validation, VertexVisibilityChangesOnlyAcrossItsEVSegmentsInRandomScenes) {
  for (unsigned seed = 1; seed <= 25; ++seed)
    expect_complete(random_scene(seed, true), 0, 100, "random scene " + std::to_string(seed));
}

}  // namespace
}  // namespace penumbra::discontinuity
