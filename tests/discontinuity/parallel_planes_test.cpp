// Heckbert 1992, figures 5 and 6: a triangular emitter, a rectangular
// occluder and a receiver in parallel planes, where every critical line has a
// closed form (central projections onto the receiver plane).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "discontinuity/critical.h"
#include "support/scenes.h"

namespace penumbra::discontinuity {
namespace {

using scene::Scene;

constexpr double kEmitterZ = 2, kOccluderZ = 1;

struct Fig5 {
  Scene scene;
  int emitter = -1, occluder = -1, floor = -1;
  std::vector<Vec3> e, o;  // emitter and occluder vertices
};

// Triangle of circumradius r at height 2 facing down, turned by `phi`;
// rectangle [-0.3, 0.3] x [-0.2, 0.2] at height 1 facing up; floor at 0.
Fig5 make_fig5(double phi, double r = 0.15) {
  Fig5 f;
  const int white = test::add_material(f.scene, "white", Rgb::all(0.5));
  const int lamp = test::add_material(f.scene, "lamp", Rgb::all(0), Rgb::all(10));
  // Counter-clockwise seen from below: decreasing angle seen from above.
  for (int i = 0; i < 3; ++i) {
    const double a = phi - 2 * kPi * i / 3;
    f.e.push_back({r * std::cos(a), r * std::sin(a), kEmitterZ});
  }
  f.emitter = test::add_face(f.scene, f.e, lamp, 1);
  f.occluder = test::add_rect_z(f.scene, -0.3, 0.3, -0.2, 0.2, kOccluderZ, true, white, 2);
  f.o = f.scene.faces[std::size_t(f.occluder)].vertices;
  f.floor = test::add_rect_z(f.scene, -5, 5, -5, 5, 0, true, white, 3);
  return f;
}

// Central projection of o from e onto the plane z = 0.
Vec3 project(const Vec3& e, const Vec3& o) { return e + (o - e) * (e.z / (e.z - o.z)); }

Vec2 xy(const Vec3& p) { return {p.x, p.y}; }

struct Line {
  Vec2 p, q;
};

double distance_to_line(const Vec2& x, const Line& l) {
  const Vec2 d = l.q - l.p;
  return std::abs(cross(d, x - l.p)) / length(d);
}

// The expected critical lines on the floor: EV lines through the projections
// of an occluder edge's ends from one emitter vertex, VE lines through the
// projections of an emitter edge's ends from one occluder vertex.
std::vector<Line> expected_lines(const Fig5& f) {
  std::vector<Line> lines;
  for (const Vec3& e : f.e)
    for (std::size_t k = 0; k < f.o.size(); ++k)
      lines.push_back({xy(project(e, f.o[k])), xy(project(e, f.o[(k + 1) % f.o.size()]))});
  for (const Vec3& v : f.o)
    for (std::size_t j = 0; j < f.e.size(); ++j)
      lines.push_back({xy(project(f.e[j], v)), xy(project(f.e[(j + 1) % f.e.size()], v))});
  return lines;
}

std::vector<Vec2> convex_hull(std::vector<Vec2> p) {
  std::sort(p.begin(), p.end(),
            [](const Vec2& a, const Vec2& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  std::vector<Vec2> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 1] - h[k - 2], p[i] - h[k - 2]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 1] - h[k - 2], p[i] - h[k - 2]) <= 0) --k;
    h[k++] = p[i];
  }
  h.resize(k - 1);
  return h;
}

// Sutherland-Hodgman: the part of convex `poly` left of every edge of convex
// counter-clockwise `clip`.
std::vector<Vec2> intersect_convex(std::vector<Vec2> poly, const std::vector<Vec2>& clip) {
  for (std::size_t i = 0; i < clip.size() && !poly.empty(); ++i) {
    const Vec2 a = clip[i], b = clip[(i + 1) % clip.size()];
    std::vector<Vec2> out;
    for (std::size_t j = 0; j < poly.size(); ++j) {
      const Vec2 p = poly[j], q = poly[(j + 1) % poly.size()];
      const double dp = cross(b - a, p - a), dq = cross(b - a, q - a);
      if (dp >= 0) out.push_back(p);
      if ((dp >= 0) != (dq >= 0)) out.push_back(p + (q - p) * (dp / (dp - dq)));
    }
    poly = out;
  }
  return poly;
}

std::vector<Vec2> ccw(std::vector<Vec2> p) {
  double a = 0;
  for (std::size_t i = 0; i < p.size(); ++i) a += cross(p[i], p[(i + 1) % p.size()]);
  if (a < 0) std::reverse(p.begin(), p.end());
  return p;
}

// Segments on face `face` in world coordinates, reduced to the floor's x, y.
std::vector<Line> floor_segments(const Fig5& f, const std::vector<CriticalSegment>& segs) {
  const Frame& frame = f.scene.faces[std::size_t(f.floor)].frame;
  std::vector<Line> out;
  for (const CriticalSegment& s : segs)
    if (s.face == f.floor) out.push_back({xy(frame.to_world(s.a)), xy(frame.to_world(s.b))});
  return out;
}

double distance_to_segments(const Vec2& x, const std::vector<Line>& segs) {
  double d = INFINITY;
  for (const Line& s : segs) d = std::min(d, distance_to_segment(x, s.p, s.q));
  return d;
}

// Every sample of the closed outline `poly` lies on a computed segment.
void expect_outline_covered(const std::vector<Vec2>& poly, const std::vector<Line>& segs,
                            double tolerance, const char* what) {
  ASSERT_GE(poly.size(), 3u) << what;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vec2 a = poly[i], b = poly[(i + 1) % poly.size()];
    for (int k = 0; k <= 40; ++k) {
      const Vec2 x = a + (b - a) * (k / 40.0);
      EXPECT_LE(distance_to_segments(x, segs), tolerance)
          << what << " boundary point " << x << " (edge " << i << ") is on no critical segment";
    }
  }
}

TEST(ParallelPlanes, SegmentsLieOnTheClosedFormLines) {
  const Fig5 f = make_fig5(0.3);
  CriticalStats stats;
  const auto segs = critical_segments(f.scene, {}, &stats);
  const auto lines = expected_lines(f);
  // 1e-9 of the scene diameter: the segments are computed by a handful of
  // plane intersections and one central projection in doubles (errors
  // ~1e-15 relative); 1e-9 leaves a wide margin and is still a million times
  // finer than the distance between the closest two distinct expected lines.
  const double tol = 1e-9 * f.scene.diameter();
  ASSERT_FALSE(segs.empty());
  for (const CriticalSegment& s : segs) {
    EXPECT_EQ(s.face, f.floor) << "a critical segment off the receiver";
    EXPECT_EQ(s.degree, 2);
    EXPECT_EQ(s.emitter, f.emitter);
    EXPECT_EQ(s.occluder, f.occluder);
  }
  for (const Line& s : floor_segments(f, segs)) {
    double best = INFINITY;
    for (const Line& l : lines)
      best = std::min(best, std::max(distance_to_line(s.p, l), distance_to_line(s.q, l)));
    EXPECT_LE(best, tol) << "segment " << s.p << " " << s.q << " is on no expected line";
  }
  // 3 x 4 EV and 4 x 3 VE wedges of the occluder, each unobstructed: one
  // segment each.
  EXPECT_EQ(segs.size(), 24u);
}

TEST(ParallelPlanes, PenumbraAndUmbraBoundariesAreCovered) {
  for (double phi : {0.3, 1.1, 2.0}) {
    const Fig5 f = make_fig5(phi);
    const auto segs = floor_segments(f, critical_segments(f.scene, {}));
    // Projections of the occluder from each emitter vertex, computed here
    // from the scene's numbers only.
    std::vector<Vec2> all;
    std::vector<std::vector<Vec2>> quads;
    for (const Vec3& e : f.e) {
      std::vector<Vec2> q;
      for (const Vec3& o : f.o) q.push_back(xy(project(e, o)));
      quads.push_back(ccw(q));
      all.insert(all.end(), q.begin(), q.end());
    }
    // The penumbra (the union of the occluder's projections from every point
    // of the convex emitter) is the convex hull of the vertex projections;
    // the umbra is the intersection of the vertex projections.
    const std::vector<Vec2> penumbra = convex_hull(all);
    std::vector<Vec2> umbra = quads[0];
    for (std::size_t i = 1; i < quads.size(); ++i) umbra = intersect_convex(umbra, quads[i]);
    // Same tolerance and reason as above.
    const double tol = 1e-9 * f.scene.diameter();
    expect_outline_covered(penumbra, segs, tol, "penumbra");
    expect_outline_covered(umbra, segs, tol, "umbra");
  }
}

// Figure 6: turning the emitter until one of its edges is parallel to (hence
// coplanar with) two occluder edges makes, for each of them, the four wedges
// EV(e_j), EV(e_j+1) x occluder edge and VE(o_k), VE(o_k+1) x emitter edge
// coincide: one degree-1 curve instead of separate degree-2 curves.
TEST(ParallelPlanes, CoplanarEdgesGiveOneDegreeOneCurve) {
  // phi = 30 degrees puts the emitter's vertices at 30, -90 and 150
  // degrees: its edge 2 (vertices 2 and 0, at 150 and 30 degrees) is
  // horizontal, parallel to the occluder's edges y = -0.2 and y = 0.2.
  const double parallel = kPi / 6;
  const Fig5 f = make_fig5(parallel);
  const auto segs = critical_segments(f.scene, {});
  const Frame& frame = f.scene.faces[std::size_t(f.floor)].frame;
  std::vector<Line> degree1;
  for (const CriticalSegment& s : segs)
    if (s.degree == 1) degree1.push_back({xy(frame.to_world(s.a)), xy(frame.to_world(s.b))});
  // The two coincident groups, each one united segment; the other 16 wedges
  // (EV of the third vertex with those edges, and everything with the other
  // two occluder edges or emitter edges) stay one degree-2 segment each.
  ASSERT_EQ(degree1.size(), 2u);
  EXPECT_EQ(segs.size(), 18u);
  // Each degree-1 segment is horizontal (the coincident plane meets the floor
  // in a line parallel to the edges), on its own line, and no degree-2
  // segment lies on that line. Tolerance as above.
  const double tol = 1e-9 * f.scene.diameter();
  for (const Line& d : degree1) {
    EXPECT_NEAR(d.p.y, d.q.y, tol);
    for (const CriticalSegment& s : segs) {
      if (s.degree != 2) continue;
      const Vec2 a = xy(frame.to_world(s.a)), b = xy(frame.to_world(s.b));
      EXPECT_FALSE(distance_to_line(a, d) <= tol && distance_to_line(b, d) <= tol)
          << "a degree-2 segment on the degree-1 line y = " << d.p.y;
    }
  }
  EXPECT_GT(std::abs(degree1[0].p.y - degree1[1].p.y), 0.1);

  // Just off parallel (1e-3 rad, far above the 1e-6 coplanarity tolerance)
  // the wedges are distinct again: all degree 2, one segment per wedge.
  for (double delta : {-1e-3, 1e-3}) {
    const Fig5 g = make_fig5(parallel + delta);
    const auto near = critical_segments(g.scene, {});
    EXPECT_EQ(near.size(), 24u);
    for (const CriticalSegment& s : near) EXPECT_EQ(s.degree, 2);
  }
}

// A small, distant polygon light is still an area light: its shadow edges are
// degree 2, not the point light's degree 0 (paper 2.2; no special case).
TEST(ParallelPlanes, SmallEmitterIsStillAnAreaLight) {
  const Fig5 f = make_fig5(0.3, 1e-4);
  const auto segs = critical_segments(f.scene, {});
  EXPECT_EQ(segs.size(), 24u);
  for (const CriticalSegment& s : segs) EXPECT_EQ(s.degree, 2);
}

}  // namespace
}  // namespace penumbra::discontinuity
