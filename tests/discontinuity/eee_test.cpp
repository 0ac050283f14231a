// EEE events (discontinuity/eee.h) on the scene of two skew strips under a
// square lamp (tests/data/discontinuity/eee_skew_bars.json), against an
// oracle the code did not produce: the test's own construction of the
// quadric. A floor point x lies on the surface of (emitter edge e, occluder
// edges a, b) when the line through x meeting the lines of a and b (the
// intersection of the planes (x, a) and (x, b)) also meets the line of e:
// g(x), the signed distance between that line and e's, is zero there. And
// the curve's points the test finds itself, walking e and intersecting the
// line through E(t), a and b with the floor, must all lie on the polylines.
#include "discontinuity/eee.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "../support/scenes.h"
#include "discontinuity/critical.h"
#include "geometry/polygon.h"
#include "scene/scene.h"
#include "util/rng.h"

namespace penumbra::discontinuity {
namespace {

using scene::Scene;

Scene load_bars() {
  return scene::load_scene(std::string(PENUMBRA_SOURCE_DIR) +
                           "/tests/data/discontinuity/eee_skew_bars.json");
}

struct Edge {
  Vec3 a, b;
};

Edge face_edge(const Scene& s, int f, int k) {
  const auto& v = s.faces[std::size_t(f)].vertices;
  return {v[std::size_t(k)], v[(std::size_t(k) + 1) % v.size()]};
}

// g(x): the signed distance between the line through x meeting the lines of
// a and b, and the line of e.
double quadric_residual(const Vec3& x, const Edge& e, const Edge& a, const Edge& b) {
  const Vec3 d = cross(cross(a.b - a.a, a.a - x), cross(b.b - b.a, b.a - x));
  const Vec3 c = cross(d, e.b - e.a);
  return dot(e.a - x, c) / length(c);
}

// Is there a root of g on the floor segment x - r n .. x + r n?
bool root_within(const Vec3& x, const Vec3& n, double r, const Edge& e, const Edge& a,
                 const Edge& b) {
  const double g0 = quadric_residual(x - n * r, e, a, b), g1 = quadric_residual(x + n * r, e, a, b);
  return (g0 <= 0 && g1 >= 0) || (g0 >= 0 && g1 <= 0);
}

struct Key {
  int j, fa, ka, fb, kb;
  bool operator<(const Key& o) const {
    return std::tie(j, fa, ka, fb, kb) < std::tie(o.j, o.fa, o.ka, o.fb, o.kb);
  }
};

// The scene's exact curve points on the floor, by the test's own
// construction: for each lamp edge j and each pair of strip edges (one of
// each strip: edges of one planar face are coplanar, not skew), the line
// through E(t) meeting both, where it touches both within their segments
// going down from the lamp, upper strip first, and lands on the floor. In
// this scene nothing else can block such a line: it crosses each strip's
// plane once, at the strip's edge.
std::map<Key, std::vector<Vec3>> oracle_points(const Scene& s, int lamp, int upper, int lower,
                                               int floor, int samples) {
  std::map<Key, std::vector<Vec3>> out;
  const scene::Face& fl = s.faces[std::size_t(floor)];
  for (int j = 0; j < 4; ++j)
    for (int ka = 0; ka < 4; ++ka)
      for (int kb = 0; kb < 4; ++kb) {
        const Edge e = face_edge(s, lamp, j), a = face_edge(s, upper, ka),
                   b = face_edge(s, lower, kb);
        for (int i = 0; i <= samples; ++i) {
          const Vec3 p = e.a + (e.b - e.a) * (double(i) / samples);
          Vec3 d = cross(cross(a.b - a.a, a.a - p), cross(b.b - b.a, b.a - p));
          if (d.y > 0) d = -d;  // downwards
          // Where p + l d meets a's and b's lines (least squares of the two
          // lines' closest points: exact when they meet).
          auto touch = [&](const Edge& q, double& l, double& u) {
            const Vec3 dq = q.b - q.a, w = q.a - p, c = cross(d, dq);
            l = dot(cross(w, dq), c) / dot(c, c);
            u = dot(cross(w, d), c) / dot(c, c);
          };
          double la, ua, lb, ub;
          touch(a, la, ua);
          touch(b, lb, ub);
          if (!(ua > 0 && ua < 1 && ub > 0 && ub < 1 && la > 0 && lb > la)) continue;
          const Vec3 x = p + d * (-p.y / d.y);
          if (!point_in_polygon(fl.local, fl.frame.to_local(x))) continue;
          out[{j, upper, ka, lower, kb}].push_back(x);
        }
      }
  return out;
}

int face_named(const Scene& s, const std::string& name) {
  for (std::size_t f = 0; f < s.faces.size(); ++f)
    if (s.object_names[std::size_t(s.faces[f].object)] == name) return int(f);
  ADD_FAILURE() << "no face of " << name;
  return -1;
}

// Every EEE polyline lies on the quadric: its vertices within 1e-9 of the
// scene diameter (they are exact curve points, to rounding), the middle of
// each chord within the stated deviation bound (the subdivision's rule);
// every point of the exact curve the test finds is within the bound of its
// polyline (none is missing); and the segments name the edges that made
// them. The deliberate bugs tried: every third EEE segment dropped (the
// coverage check fails: 19,995 of the 64,016 oracle points are off their
// polylines, and the chains break), and the occluder order reversed in the
// tracer (lambda_b < lambda_a: no curve at all, the counts fail).
TEST(EeeEvents, PolylinesLieOnTheQuadricAndCoverIt) {
  const Scene s = load_bars();
  const int floor = face_named(s, "floor"), upper = face_named(s, "upper bar"),
            lower = face_named(s, "lower bar"), lamp = face_named(s, "lamp");
  ASSERT_GE(std::min({floor, upper, lower, lamp}), 0);
  CriticalStats stats;
  const auto segs = critical_segments(s, {}, &stats);
  const double bound = eee_deviation_bound(s);
  const double L = s.diameter();
  EXPECT_DOUBLE_EQ(bound, kEeeDeviation * L);  // no point light: the scene's own diameter

  std::map<Key, std::vector<const CriticalSegment*>> by_key;
  for (const CriticalSegment& c : segs) {
    if (c.kind != CurveKind::kEEE) continue;
    EXPECT_EQ(c.face, floor);
    EXPECT_EQ(c.degree, 2);
    EXPECT_EQ(c.emitter, lamp);
    by_key[{c.emitter_edge, c.occluder, c.edge, c.occluder2, c.edge2}].push_back(&c);
  }
  const auto oracle = oracle_points(s, lamp, upper, lower, floor, 4000);
  // Every lamp edge with each long edge of either strip: 4 x 2 x 2 curves
  // (the strips' short ends do not reach the lamp's lines).
  EXPECT_EQ(oracle.size(), 16u);
  EXPECT_EQ(by_key.size(), oracle.size());
  EXPECT_EQ(stats.eee_curves, 16u);

  const Frame& frame = s.faces[std::size_t(floor)].frame;
  // Vertices: 1e-9 L, far above the bisection's and the evaluation's
  // rounding (about 1e-15 L), far below the bound.
  const double vertex_tol = 1e-9 * L;
  int chords = 0, vertices_off = 0, midpoints_off = 0;
  double worst_mid = 0;
  for (const auto& [key, pieces] : by_key) {
    const Edge e = face_edge(s, lamp, key.j), a = face_edge(s, key.fa, key.ka),
               b = face_edge(s, key.fb, key.kb);
    EXPECT_EQ(key.fa, upper) << "occluder a must be the strip the lines meet first";
    for (std::size_t i = 0; i < pieces.size(); ++i) {
      const CriticalSegment& c = *pieces[i];
      if (i > 0) {  // one chain
        EXPECT_EQ(c.curve, pieces[i - 1]->curve);
        EXPECT_TRUE(c.a.x == pieces[i - 1]->b.x && c.a.y == pieces[i - 1]->b.y);
      }
      const Vec3 x0 = frame.to_world(c.a), x1 = frame.to_world(c.b);
      const Vec3 n = normalize(cross(s.faces[std::size_t(floor)].normal, x1 - x0));
      for (const Vec3& x : {x0, x1})
        if (!root_within(x, n, vertex_tol, e, a, b)) ++vertices_off;
      // The chord's middle (the subdivision's rule), and how far from the
      // curve it is (the root along the normal, by bisection).
      const Vec3 m = (x0 + x1) * 0.5;
      ++chords;
      if (!root_within(m, n, bound, e, a, b)) ++midpoints_off;
      double lo = -2 * bound, hi = 2 * bound;
      if ((quadric_residual(m + n * lo, e, a, b) > 0) ==
          (quadric_residual(m + n * hi, e, a, b) > 0))
        continue;
      for (int k = 0; k < 60; ++k) {
        const double mid = 0.5 * (lo + hi);
        ((quadric_residual(m + n * mid, e, a, b) > 0) == (quadric_residual(m + n * lo, e, a, b) > 0)
             ? lo
             : hi) = mid;
      }
      worst_mid = std::max(worst_mid, std::abs(lo));
    }
  }
  std::cout << "[ eee ] " << by_key.size() << " curves, " << chords << " chords, bound " << bound
            << " m; worst chord middle " << worst_mid << " m off the quadric\n";
  EXPECT_EQ(vertices_off, 0);
  EXPECT_EQ(midpoints_off, 0);
  // Not vacuous: the conics bend enough to need subdivision, and not so
  // finely that the bound says nothing (the worst middle uses most of it).
  EXPECT_GT(chords, 10 * int(by_key.size()));
  EXPECT_GT(worst_mid, 0.5 * bound);

  // Coverage: every oracle point within the bound of its own polyline.
  // Tolerance: 1.02 times the bound. The rule holds at the chords'
  // parameter midpoints; elsewhere on a chord the curve's distance to it is
  // c (t - t0)(t1 - t) plus terms of higher order in the chord's parameter
  // length, largest near the middle (measured: the farthest of the 64,016
  // oracle points is 0.9975 of the bound from its polyline, and no chord's
  // curve strays farther than its middle by more than 1e-5 of the bound).
  int off = 0, checked = 0;
  double worst = 0;
  for (const auto& [key, points] : oracle) {
    const auto it = by_key.find(key);
    if (it == by_key.end()) {
      off += int(points.size());
      continue;
    }
    for (const Vec3& x : points) {
      const Vec2 q = frame.to_local(x);
      double d = INFINITY;
      for (const CriticalSegment* c : it->second)
        d = std::min(d, distance_to_segment(q, c->a, c->b));
      ++checked;
      worst = std::max(worst, d);
      if (d > 1.02 * bound) ++off;
    }
  }
  std::cout << "[ eee ] coverage: " << checked << " oracle points, worst " << worst
            << " m from its polyline, " << off << " beyond 1.02 bound\n";
  EXPECT_EQ(off, 0);
  EXPECT_GT(checked, 4000);
}

// The option turns them off, and nothing else changes.
TEST(EeeEvents, OptionOffLeavesTheOtherSegments) {
  const Scene s = load_bars();
  CriticalOptions off;
  off.eee = false;
  const auto with = critical_segments(s, {}), without = critical_segments(s, off);
  std::vector<CriticalSegment> rest;
  for (const CriticalSegment& c : with)
    if (c.kind != CurveKind::kEEE) rest.push_back(c);
  ASSERT_EQ(rest.size(), without.size());
  for (std::size_t i = 0; i < rest.size(); ++i) {
    EXPECT_EQ(rest[i].face, without[i].face);
    EXPECT_TRUE(rest[i].a.x == without[i].a.x && rest[i].a.y == without[i].a.y &&
                rest[i].b.x == without[i].b.x && rest[i].b.y == without[i].b.y);
  }
  EXPECT_GT(with.size(), without.size());
}

// A box of half sizes hx, hy from height z0 to z1, turned by `yaw` about the
// vertical through (cx, cy): six outward faces, one object.
void add_turned_box(Scene& s, double cx, double cy, double hx, double hy, double z0, double z1,
                    double yaw, int material, int object) {
  const double c = std::cos(yaw), sn = std::sin(yaw);
  Vec3 v[8];
  for (int i = 0; i < 8; ++i) {
    const double x = i & 1 ? hx : -hx, y = i & 2 ? hy : -hy;
    v[i] = {cx + c * x - sn * y, cy + sn * x + c * y, i & 4 ? z1 : z0};
  }
  // As test::add_box: counter-clockwise seen from outside (a turn keeps it).
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                       {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) test::add_face(s, {v[f[0]], v[f[1]], v[f[2]], v[f[3]]}, material, object);
}

// Random clutter under a turned square lamp: tables (a thin top on four
// legs, turned) with boxes under and on them, and boxes between, on a floor.
Scene clutter(std::uint64_t seed) {
  Rng rng(seed);
  auto in = [&](double lo, double hi) { return lo + (hi - lo) * rng.uniform(); };
  Scene s;
  const int grey = test::add_material(s, "grey", Rgb::all(0.5));
  const int light = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(10));
  test::add_face(s, {{-3, -3, 0}, {3, -3, 0}, {3, 3, 0}, {-3, 3, 0}}, grey, 0);
  {
    const double yaw = in(0.1, 0.6), h = 0.3, c = std::cos(yaw), sn = std::sin(yaw);
    auto at = [&](double x, double y) { return Vec3{c * x - sn * y, sn * x + c * y, 2.6}; };
    // Facing down: counter-clockwise seen from below.
    test::add_face(s, {at(-h, -h), at(-h, h), at(h, h), at(h, -h)}, light, 1);
  }
  int object = 2;
  for (int t = 0; t < 3; ++t) {
    const double cx = in(-1.2, 1.2), cy = in(-1.2, 1.2), yaw = in(0, 1.5);
    const double hx = in(0.3, 0.5), hy = in(0.25, 0.4), top = in(0.7, 0.8);
    add_turned_box(s, cx, cy, hx, hy, top, top + 0.03, yaw, grey, object++);
    for (int k = 0; k < 2; ++k)  // under the top
      add_turned_box(s, cx + in(-0.2, 0.2), cy + in(-0.15, 0.15), in(0.05, 0.12), in(0.05, 0.12),
                     0.001, in(0.2, 0.5), in(0, 1.5), grey, object++);
    // on the top
    add_turned_box(s, cx + in(-0.2, 0.2), cy + in(-0.1, 0.1), in(0.05, 0.1), in(0.03, 0.08),
                   top + 0.031, top + in(0.1, 0.3), in(0, 1.5), grey, object++);
  }
  for (int k = 0; k < 4; ++k)
    add_turned_box(s, in(-1.5, 1.5), in(-1.5, 1.5), in(0.05, 0.2), in(0.05, 0.2), 0.001,
                   in(0.1, 0.9), in(0, 1.5), grey, object++);
  return s;
}

// The culls (a pair whose shaft from e to a one face crosses everywhere,
// a triple whose lines a proof piece by piece of e shows all blocked) leave
// the EEE segments as they are: the oracle is the pass without them, which
// traces every triple. Segments compared bit for bit, in order; the culls
// must have fired, and the curves be there. The deliberate bugs tried:
// the triple proof taking only the first half of each piece's range along
// a (u_a(t0) alone, not the range to u_a(t1)) and blocks_every_segment
// testing only the two segments from p0: both change the segments of
// some seed (tests/mutation/run.py, eee-proof-range and
// eee-shaft-three-corners).
TEST(EeeEvents, CullsLeaveTheSegmentsOfRandomClutter) {
  std::uint64_t blocked_pairs = 0, blocked_triples = 0, curves = 0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const Scene s = clutter(seed);
    CriticalOptions on, off;
    on.contact = off.contact = false;
    off.eee_culls = false;
    CriticalStats son, soff;
    const auto with = critical_segments(s, on, &son), without = critical_segments(s, off, &soff);
    ASSERT_EQ(with.size(), without.size()) << "seed " << seed;
    for (std::size_t i = 0; i < with.size(); ++i) {
      const CriticalSegment &x = with[i], &y = without[i];
      ASSERT_TRUE(x.face == y.face && x.a.x == y.a.x && x.a.y == y.a.y && x.b.x == y.b.x &&
                  x.b.y == y.b.y && x.kind == y.kind && x.curve == y.curve &&
                  x.edge == y.edge && x.edge2 == y.edge2)
          << "seed " << seed << ", segment " << i;
    }
    EXPECT_EQ(soff.eee_blocked_pairs + soff.eee_blocked_triples, 0u);
    // The same pairs; of the triples (all traced without the culls) those
    // of pairs not blocked are traced or shown blocked.
    EXPECT_EQ(son.eee_pairs, soff.eee_pairs);
    EXPECT_LE(son.eee_triples + son.eee_blocked_triples, soff.eee_triples) << "seed " << seed;
    EXPECT_LT(son.eee_triples, soff.eee_triples) << "seed " << seed;
    blocked_pairs += son.eee_blocked_pairs;
    blocked_triples += son.eee_blocked_triples;
    curves += son.eee_curves;
  }
  std::cout << "clutter: " << blocked_pairs << " blocked pairs, " << blocked_triples
            << " blocked triples, " << curves << " curves\n";
  EXPECT_GT(blocked_pairs, 0u);
  EXPECT_GT(blocked_triples, 0u);
  EXPECT_GT(curves, 0u);
}

}  // namespace
}  // namespace penumbra::discontinuity
