// Tests of exact direct illumination by back-projection (transport/exact_direct).
// Oracles the code did not produce: the closed-form factor of a differential
// area to a parallel rectangle at its corner (Howell's catalogue, B-3), corner
// decompositions of it, and a brute-force Monte Carlo estimate written here
// from scratch (its own sampling, its own ray-polygon test) with its standard
// error.
#include "transport/exact_direct.h"

#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "geometry/lambert.h"
#include "scene/scene.h"
#include "util/rng.h"

namespace penumbra::transport {
namespace {

// ---------------------------------------------------------------- oracles

// Differential area at height c under a corner of a parallel a x b rectangle,
// normal towards it (Howell's catalogue, configuration B-3).
double corner_factor(double a, double b, double c) {
  double A = a / c, B = b / c;
  double sa = std::sqrt(1 + A * A), sb = std::sqrt(1 + B * B);
  return (A / sa * std::atan(B / sa) + B / sb * std::atan(A / sb)) / (2 * kPi);
}

// Hand-written segment test against a planar polygon (convex or not): the open
// segment (x, y) meets the polygon's plane at parameter t in (tiny, 1 - tiny),
// and the hit point is inside by an even-odd count in the plane projected on
// its two non-dominant axes. `tiny` keeps a segment starting on the polygon's
// plane (a receiver point touching a blocker) from counting that start.
bool segment_hits_polygon(const Vec3& x, const Vec3& y, const std::vector<Vec3>& poly) {
  Vec3 nq;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vec3& a = poly[i];
    const Vec3& b = poly[(i + 1) % poly.size()];
    nq += cross(a, b);
  }
  Vec3 d = y - x;
  double denom = dot(nq, d);
  if (denom == 0) return false;
  double t = dot(nq, poly[0] - x) / denom;
  if (!(t > 1e-12 && t < 1 - 1e-12)) return false;
  Vec3 p = x + d * t;
  int axis = 0;
  if (std::abs(nq.y) > std::abs(nq[axis])) axis = 1;
  if (std::abs(nq.z) > std::abs(nq[axis])) axis = 2;
  const int i0 = axis == 0 ? 1 : 0, i1 = axis == 2 ? 1 : 2;
  bool inside = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    double ay = poly[i][i1], by = poly[j][i1];
    if ((ay > p[i1]) != (by > p[i1])) {
      double cx = poly[i][i0] + (p[i1] - ay) * (poly[j][i0] - poly[i][i0]) / (by - ay);
      if (p[i0] < cx) inside = !inside;
    }
  }
  return inside;
}

struct Estimate {
  double mean = 0, standard_error = 0;
};

// Monte Carlo form factor from (x, n) to the parallelogram emitter
// p0 + s e1 + t e2 (s, t in [0,1]), restricted to points where `inside(s, t)`
// holds, with visibility against `blockers`: uniform samples, kernel
// cos cos / (pi r^2) times the parallelogram's area.
template <typename Inside>
Estimate monte_carlo(const Vec3& x, const Vec3& n, const Vec3& p0, const Vec3& e1, const Vec3& e2,
                     const std::vector<std::vector<Vec3>>& blockers, int samples,
                     std::uint64_t seed, Inside inside) {
  Vec3 ne = cross(e1, e2);
  double area = length(ne);
  ne = ne / area;
  Rng rng(seed);
  double sum = 0, sum2 = 0;
  for (int k = 0; k < samples; ++k) {
    double s = rng.uniform(), t = rng.uniform();
    if (!inside(s, t)) continue;
    Vec3 y = p0 + e1 * s + e2 * t;
    Vec3 d = y - x;
    double r2 = length_squared(d), r = std::sqrt(r2);
    double cx = dot(n, d) / r, cy = -dot(ne, d) / r;
    if (cx <= 0 || cy <= 0) continue;
    bool visible = true;
    for (const auto& b : blockers)
      if (segment_hits_polygon(x, y, b)) {
        visible = false;
        break;
      }
    if (!visible) continue;
    double g = area * cx * cy / (kPi * r2);
    sum += g;
    sum2 += g * g;
  }
  Estimate e;
  e.mean = sum / samples;
  double var = std::max(0.0, sum2 / samples - e.mean * e.mean);
  e.standard_error = std::sqrt(var / (samples - 1));
  return e;
}

// ---------------------------------------------------------------- scenes

constexpr int kLight = 0, kGrey = 1;

struct Builder {
  scene::Scene s;
  Builder() {
    s.materials.push_back({"light", Rgb::all(0), Rgb::all(1)});
    s.materials.push_back({"grey", Rgb::all(0.5), Rgb::all(0)});
  }
  int add(std::vector<Vec3> vertices, int material) {
    scene::Face f;
    f.vertices = std::move(vertices);
    f.material = material;
    f.object = int(s.faces.size());
    f.source = "test:" + std::to_string(s.faces.size());
    scene::finish_face(f);
    s.faces.push_back(std::move(f));
    return int(s.faces.size()) - 1;
  }
  // Axis-aligned rectangle in the plane z = const, facing -z (downward light)
  // or +z.
  int rect_z(double x0, double y0, double x1, double y1, double z, bool down, int material) {
    if (down) return add({{x0, y0, z}, {x0, y1, z}, {x1, y1, z}, {x1, y0, z}}, material);
    return add({{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}}, material);
  }
};

double rel_diff(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

std::vector<std::vector<Vec3>> faces_except(const scene::Scene& s, int a, int b) {
  std::vector<std::vector<Vec3>> out;
  for (int f = 0; f < int(s.faces.size()); ++f)
    if (f != a && f != b) out.push_back(s.faces[f].vertices);
  return out;
}

const Vec3 kUp{0, 0, 1};

// ---------------------------------------------------------------- tests

TEST(ExactDirect, UnoccludedEqualsLambertAndClosedForm) {
  // Sizes and heights spanning wide and narrow solid angles.
  const double cases[][3] = {{1, 1, 1}, {2, 0.5, 1.5}, {0.1, 3, 0.7}, {5, 5, 0.2}};
  for (const auto& c : cases) {
    Builder b;
    int light = b.rect_z(0, 0, c[0], c[1], c[2], true, kLight);
    int floor = b.rect_z(-1, -1, 1, 1, 0, false, kGrey);
    ExactDirect exact(b.s);
    double f = exact.visible_form_factor({0, 0, 0}, kUp, floor, light);
    double lambert = point_polygon_form_factor({0, 0, 0}, kUp, b.s.faces[light].vertices);
    // Same formula on the same vertices when nothing occludes; 1e-12 leaves
    // room for any rounding of a re-expressed contour (a few ulps per term).
    EXPECT_LE(rel_diff(f, lambert), 1e-12) << c[0] << " " << c[1] << " " << c[2];
    // The closed form is a different expression of the same integral: only
    // rounding separates them (about 1e-15); 1e-9 as asked of the engine.
    EXPECT_LE(rel_diff(f, corner_factor(c[0], c[1], c[2])), 1e-9);
  }
}

TEST(ExactDirect, UnoccludedTiltedReceiversEqualLambert) {
  // Receiver normals that put part of the light below the horizon, so both
  // the plain path and the clipped polygon set path are exercised. The L-shaped
  // light with a blocker that projects into its notch forces the exact boolean
  // path with nothing actually removed.
  Builder b;
  int light = b.add({{0, 0, 2}, {0, 2, 2}, {1, 2, 2}, {1, 1, 2}, {2, 1, 2}, {2, 0, 2}}, kLight);
  // Blocker at z = 1 seen from the origin projects (x2) to [1.2, 1.8]^2 at z = 2:
  // inside the notch [1, 2]^2 of the L, inside its bounding box.
  b.rect_z(0.6, 0.6, 0.9, 0.9, 1, false, kGrey);
  ExactDirect exact(b.s);
  Rng rng(7);
  for (int k = 0; k < 20; ++k) {
    Vec3 n = normalize(Vec3{rng.uniform() * 2 - 1, rng.uniform() * 2 - 1, rng.uniform()});
    double f = exact.visible_form_factor({0, 0, 0}, n, -1, light);
    double lambert = point_polygon_form_factor({0, 0, 0}, n, b.s.faces[light].vertices);
    // Exact boolean then Lambert on vertices rounded back to doubles (one
    // rounding each, relative 1e-16): a few ulps per contour term.
    EXPECT_LE(std::abs(f - lambert), 1e-12 * std::max(lambert, 1e-3)) << n;
  }
}

TEST(ExactDirect, FullUmbraIsExactlyZero) {
  Builder b;
  int light = b.rect_z(-0.5, -0.5, 0.5, 0.5, 2, true, kLight);
  b.rect_z(-3, -3, 3, 3, 1, false, kGrey);
  ExactDirect exact(b.s);
  for (Vec3 x : {Vec3{0, 0, 0}, Vec3{1.2, -0.7, 0}, Vec3{2, 2, 0.5}})
    EXPECT_EQ(exact.visible_form_factor(x, kUp, -1, light), 0.0) << x;
  // A receiver point whose pyramid just fits in the blocker's shadow.
  EXPECT_EQ(exact.visible_form_factor({0, 0, 0.99}, kUp, -1, light), 0.0);
}

TEST(ExactDirect, HalfCoveredLightGivesHalfLightFactor) {
  Builder b;
  int light = b.rect_z(-1, -1, 1, 1, 2, true, kLight);
  // Covers y < 0 at z = 1; from any x with y = 0 on the floor its edge projects
  // to y = 0 on the light, through the middle.
  b.rect_z(-4, -4, 4, 0, 1, false, kGrey);
  ExactDirect exact(b.s);
  // Exact boolean, result vertices exact in doubles (the projections of
  // y = 0 are exact): only the contour sum rounds, so 1e-12 relative.
  double f0 = exact.visible_form_factor({0, 0, 0}, kUp, -1, light);
  EXPECT_LE(rel_diff(f0, 2 * corner_factor(1, 1, 2)), 1e-12);
  // Off-centre: the visible half [-1,1] x [0,1] seen from (0.25, 0, 0) is two
  // corner rectangles, 1.25 x 1 and 0.75 x 1.
  double f1 = exact.visible_form_factor({0.25, 0, 0}, kUp, -1, light);
  EXPECT_LE(rel_diff(f1, corner_factor(1.25, 1, 2) + corner_factor(0.75, 1, 2)), 1e-12);
}

struct PenumbraCase {
  Vec3 x, n;
};

void expect_matches_monte_carlo(const scene::Scene& s, int light, int receiver,
                                const std::vector<PenumbraCase>& cases, std::uint64_t seed) {
  ExactDirect exact(s);
  const auto& lv = s.faces[light].vertices;  // a parallelogram light
  Vec3 p0 = lv[0], e1 = lv[1] - lv[0], e2 = lv[3] - lv[0];
  auto blockers = faces_except(s, light, receiver);
  int k = 0;
  for (const PenumbraCase& c : cases) {
    double f = exact.visible_form_factor(c.x, c.n, receiver, light);
    Estimate mc = monte_carlo(c.x, c.n, p0, e1, e2, blockers, 200000, seed + k++,
                              [](double, double) { return true; });
    // Four standard errors of the estimate: a false alarm per comparison has
    // probability about 6e-5 (and the seeds are fixed). Where the estimate has
    // no spread (full light or full umbra), an absolute 1e-12 for rounding.
    EXPECT_LE(std::abs(f - mc.mean), 4 * mc.standard_error + 1e-12)
        << "x " << c.x << " n " << c.n << " exact " << f << " mc " << mc.mean << " se "
        << mc.standard_error;
  }
}

TEST(ExactDirect, PenumbraMatchesMonteCarlo) {
  Builder b;
  int light = b.rect_z(-0.5, -0.5, 0.5, 0.5, 2, true, kLight);
  int floor = b.rect_z(-4, -4, 4, 4, 0, false, kGrey);
  // A 0.6 square blocker centred at (0, 0, 1), turned 30 degrees about z and
  // tilted 20 degrees about x: no edge parallel to an edge of the light.
  const double a = 30 * kPi / 180, t = 20 * kPi / 180;
  Vec3 u{std::cos(a), std::sin(a), 0}, v{-std::sin(a), std::cos(a), 0};
  v = v * std::cos(t) + kUp * std::sin(t);
  Vec3 c{0, 0, 1};
  b.add(
      {c - u * 0.3 - v * 0.3, c + u * 0.3 - v * 0.3, c + u * 0.3 + v * 0.3, c - u * 0.3 + v * 0.3},
      kGrey);
  std::vector<PenumbraCase> cases;
  for (double px : {0.0, 0.15, 0.3, 0.45, 0.6, 0.9}) cases.push_back({{px, 0.1, 0}, kUp});
  cases.push_back({{0.4, 0.3, 0}, normalize(Vec3{-0.5, 0.2, 1})});
  cases.push_back({{0.2, -0.5, 0.3}, normalize(Vec3{1, 0, 0.3})});
  expect_matches_monte_carlo(b.s, light, floor, cases, 1000);
}

TEST(ExactDirect, BlockerStraddlingHorizonMatchesMonteCarlo) {
  // Receiver normal (1, 0, 1)/sqrt 2 at the origin: the light's part x < -2 is
  // below the horizon, and so is the blocker's part x < -1.
  Builder b;
  int light = b.rect_z(-3, -1, 1, 1, 2, true, kLight);
  b.rect_z(-1.5, -0.5, -0.5, 0.5, 1, false, kGrey);
  Vec3 n = normalize(Vec3{1, 0, 1});
  expect_matches_monte_carlo(b.s, light, -1, {{{0, 0, 0}, n}, {{0.1, 0.2, 0}, n}}, 2000);
}

TEST(ExactDirect, BlockerBehindLightHasNoEffect) {
  Builder b;
  int light = b.rect_z(-0.5, -0.5, 0.5, 0.5, 2, true, kLight);
  b.rect_z(-3, -3, 3, 3, 2.5, false, kGrey);  // above the downward light
  b.rect_z(-3, -3, 3, 3, 2, true, kGrey);     // in the light's own plane, around it
  ExactDirect exact(b.s);
  for (Vec3 x : {Vec3{0, 0, 0}, Vec3{0.7, 0.2, 1}}) {
    double f = exact.visible_form_factor(x, kUp, -1, light);
    // Nothing may change: the plain Lambert factor up to rounding (1e-12).
    EXPECT_LE(rel_diff(f, point_polygon_form_factor(x, kUp, b.s.faces[light].vertices)), 1e-12);
  }
}

TEST(ExactDirect, BlockerBelowHorizonHasNoEffect) {
  // Receiver normal (1, 0, 1)/sqrt 2: the blocker at z = 1, x in [-1.5, -1.05]
  // lies inside the pyramid towards the light's part x < -2, but below the
  // horizon (x + z < 0), like that part of the light.
  Builder b;
  int light = b.rect_z(-3, -1, 1, 1, 2, true, kLight);
  b.rect_z(-1.5, -0.5, -1.05, 0.5, 1, false, kGrey);
  b.rect_z(-3, -3, 3, 3, -0.5, false, kGrey);  // under the receiver's plane
  ExactDirect exact(b.s);
  Vec3 n = normalize(Vec3{1, 0, 1});
  double f = exact.visible_form_factor({0, 0, 0}, n, -1, light);
  // Unchanged up to rounding: 1e-12 relative.
  EXPECT_LE(rel_diff(f, point_polygon_form_factor({0, 0, 0}, n, b.s.faces[light].vertices)), 1e-12);
}

TEST(ExactDirect, BlockerSeenEdgeOnHasNoEffect) {
  Builder b;
  int light = b.rect_z(-0.5, -0.5, 0.5, 0.5, 2, true, kLight);
  // In the planes y = 0 and x = 0.25, which both contain the receiver points:
  // each projects to a segment. Both orientations, since faces block from both
  // sides.
  b.add({{-0.3, 0, 0.5}, {0.3, 0, 0.5}, {0.3, 0, 1.5}, {-0.3, 0, 1.5}}, kGrey);
  b.add({{-0.2, 0, 0.7}, {-0.2, 0, 1.2}, {0.4, 0, 1.2}, {0.4, 0, 0.7}}, kGrey);
  b.add({{0.25, -0.2, 0.4}, {0.25, 0.3, 0.4}, {0.25, 0.3, 1.4}, {0.25, -0.2, 1.4}}, kGrey);
  ExactDirect exact(b.s);
  for (Vec3 x : {Vec3{0.25, 0, 0}, Vec3{0.25, 0, 0.3}}) {
    double f = exact.visible_form_factor(x, kUp, -1, light);
    // Unchanged up to rounding: 1e-12 relative.
    EXPECT_LE(rel_diff(f, point_polygon_form_factor(x, kUp, b.s.faces[light].vertices)), 1e-12)
        << x;
  }
}

TEST(ExactDirect, OverlappingCoplanarBlockersActAsTheirUnion) {
  Builder one, two, edge;
  int light = one.rect_z(-0.5, -0.5, 0.5, 0.5, 2, true, kLight);
  two.rect_z(-0.5, -0.5, 0.5, 0.5, 2, true, kLight);
  edge.rect_z(-0.5, -0.5, 0.5, 0.5, 2, true, kLight);
  one.rect_z(-0.3, -0.2, 0.3, 0.2, 1, false, kGrey);
  // Overlapping in [-0.1, 0.1] x [-0.2, 0.2], opposite orientations.
  two.rect_z(-0.3, -0.2, 0.1, 0.2, 1, false, kGrey);
  two.rect_z(-0.1, -0.2, 0.3, 0.2, 1, true, kGrey);
  // Sharing the edge x = 0 exactly, plus a third one lying inside both.
  edge.rect_z(-0.3, -0.2, 0, 0.2, 1, false, kGrey);
  edge.rect_z(0, -0.2, 0.3, 0.2, 1, false, kGrey);
  edge.rect_z(-0.2, -0.1, 0.2, 0.1, 1, false, kGrey);
  ExactDirect e1(one.s), e2(two.s), e3(edge.s);
  for (Vec3 x : {Vec3{0, 0, 0}, Vec3{0.3, 0.1, 0}, Vec3{0.6, -0.3, 0}}) {
    double f1 = e1.visible_form_factor(x, kUp, -1, light);
    // Same exact shadow region built from the same doubles: equal up to the
    // rounding of result vertices, 1e-12 relative.
    EXPECT_LE(std::abs(e2.visible_form_factor(x, kUp, -1, light) - f1), 1e-12 * f1 + 1e-15) << x;
    EXPECT_LE(std::abs(e3.visible_form_factor(x, kUp, -1, light) - f1), 1e-12 * f1 + 1e-15) << x;
  }
  expect_matches_monte_carlo(two.s, light, -1, {{{0.3, 0.1, 0}, kUp}, {{0.2, 0, 0}, kUp}}, 3000);
}

TEST(ExactDirect, BlockerTouchingReceiver) {
  // A closed box standing on the floor under the light; receiver points on
  // the floor beside it, on its contact line, and just off it.
  Builder b;
  int light = b.rect_z(-0.5, -0.5, 0.5, 0.5, 2, true, kLight);
  int floor = b.rect_z(-4, -4, 4, 4, 0, false, kGrey);
  const double h = 0.5, r = 0.25;
  b.rect_z(-r, -r, r, r, h, false, kGrey);                           // top
  b.rect_z(-r, -r, r, r, 0, true, kGrey);                            // bottom, in the floor's plane
  b.add({{r, -r, 0}, {r, r, 0}, {r, r, h}, {r, -r, h}}, kGrey);      // +x
  b.add({{-r, -r, 0}, {-r, -r, h}, {-r, r, h}, {-r, r, 0}}, kGrey);  // -x
  b.add({{-r, r, 0}, {-r, r, h}, {r, r, h}, {r, r, 0}}, kGrey);      // +y
  b.add({{-r, -r, 0}, {r, -r, 0}, {r, -r, h}, {-r, -r, h}}, kGrey);  // -y
  ExactDirect exact(b.s);
  expect_matches_monte_carlo(
      b.s, light, floor,
      {{{r + 1e-3, 0.1, 0}, kUp}, {{r, 0.1, 0}, kUp}, {{r, r, 0}, kUp}, {{r + 0.2, -r, 0}, kUp}},
      4000);
  // Continuity onto the contact line: 1e-9 away the factor differs by about
  // 1e-9 times its gradient (order 1 here); 1e-7 absolute is generous.
  double on = exact.visible_form_factor({r, 0.1, 0}, kUp, floor, light);
  double off = exact.visible_form_factor({r + 1e-9, 0.1, 0}, kUp, floor, light);
  EXPECT_GT(on, 0.0);
  EXPECT_LE(std::abs(on - off), 1e-7) << on << " " << off;
}

TEST(ExactDirect, LampHousingTouchingLightMatchesMonteCarlo) {
  // A skirt of four faces hanging from the light's edges (sharing them), so
  // occluders touch the emitter's plane on its boundary.
  Builder b;
  int light = b.rect_z(-0.5, -0.5, 0.5, 0.5, 2, true, kLight);
  const double r = 0.5, lo = 1.8, hi = 2;
  b.add({{r, -r, lo}, {r, r, lo}, {r, r, hi}, {r, -r, hi}}, kGrey);
  b.add({{-r, -r, lo}, {-r, -r, hi}, {-r, r, hi}, {-r, r, lo}}, kGrey);
  b.add({{-r, r, lo}, {-r, r, hi}, {r, r, hi}, {r, r, lo}}, kGrey);
  b.add({{-r, -r, lo}, {r, -r, lo}, {r, -r, hi}, {-r, -r, hi}}, kGrey);
  expect_matches_monte_carlo(
      b.s, light, -1,
      {{{0, 0, 0}, kUp}, {{1.2, 0.3, 0}, kUp}, {{2.5, -1, 0.5}, kUp}, {{0.3, 0.45, 1.7}, kUp}},
      6000);
  ExactDirect exact(b.s);
  // Straight below, the skirt is out of the way (seen from inside its column):
  // the plain factor up to rounding, 1e-12 relative.
  EXPECT_LE(rel_diff(exact.visible_form_factor({0, 0, 0}, kUp, -1, light),
                     point_polygon_form_factor({0, 0, 0}, kUp, b.s.faces[light].vertices)),
            1e-12);
  // Far to the side at the skirt's level: the skirt hides all of the light.
  EXPECT_EQ(exact.visible_form_factor({3, 0, 1.8}, normalize(Vec3{-1, 0, 1}), -1, light), 0.0);
}

TEST(ExactDirect, RandomClutterMatchesMonteCarlo) {
  // Twenty random quads (random size, orientation, either side) between the
  // floor and a light: overlapping and crossing each other's projections.
  Builder b;
  int light = b.rect_z(-1, -1, 1, 1, 3, true, kLight);
  Rng rng(17);
  for (int k = 0; k < 20; ++k) {
    Vec3 c{4 * rng.uniform() - 2, 4 * rng.uniform() - 2, 0.5 + 2 * rng.uniform()};
    Vec3 u = normalize(Vec3{rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5});
    Vec3 w = normalize(Vec3{rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5});
    Vec3 v = normalize(cross(w, u));
    double su = 0.1 + 0.4 * rng.uniform(), sv = 0.1 + 0.4 * rng.uniform();
    b.add({c - u * su - v * sv, c + u * su - v * sv, c + u * su + v * sv, c - u * su + v * sv},
          kGrey);
  }
  std::vector<PenumbraCase> cases;
  for (int k = 0; k < 12; ++k)
    cases.push_back({{3 * rng.uniform() - 1.5, 3 * rng.uniform() - 1.5, 0},
                     normalize(Vec3{0.6 * rng.uniform() - 0.3, 0.6 * rng.uniform() - 0.3, 1})});
  expect_matches_monte_carlo(b.s, light, -1, cases, 7000);
}

TEST(ExactDirect, GridSnappedBlockersMatchMonteCarlo) {
  // Blockers (horizontal and vertical rectangles) and receiver points snapped
  // to a quarter-unit grid, so that projected edges fall exactly on the
  // light's edges and on each other, vertices coincide and coplanar blockers
  // overlap: the exact boolean must not care.
  Builder b;
  int light = b.rect_z(-0.5, -0.5, 0.5, 0.5, 2, true, kLight);
  Rng rng(23);
  auto q = [&](double lo, double hi) {
    return lo + std::floor(rng.uniform() * ((hi - lo) * 4 + 1)) / 4;
  };
  for (int k = 0; k < 12; ++k) {
    int kind = int(rng.uniform() * 3);
    double z = q(0.25, 1.75), x0 = q(-1, 1), y0 = q(-1, 1), x1 = x0 + q(0.25, 1),
           y1 = y0 + q(0.25, 1), z1 = std::min(2.0, z + q(0.25, 1));
    if (kind == 0) b.rect_z(x0, y0, x1, y1, z, k % 2 == 0, kGrey);
    if (kind == 1) b.add({{x0, y0, z}, {x1, y0, z}, {x1, y0, z1}, {x0, y0, z1}}, kGrey);
    if (kind == 2) b.add({{x0, y0, z}, {x0, y0, z1}, {x0, y1, z1}, {x0, y1, z}}, kGrey);
  }
  std::vector<PenumbraCase> cases;
  for (int k = 0; k < 10; ++k) cases.push_back({{q(-1.5, 1.5), q(-1.5, 1.5), 0}, kUp});
  expect_matches_monte_carlo(b.s, light, -1, cases, 8000);
}

TEST(ExactDirect, NonConvexLightAndBlockerMatchMonteCarlo) {
  Builder b;
  // L-shaped light (the square [0,1]^2 minus [0.5,1]^2) facing down at z = 2.
  int light =
      b.add({{0, 0, 2}, {0, 1, 2}, {0.5, 1, 2}, {0.5, 0.5, 2}, {1, 0.5, 2}, {1, 0, 2}}, kLight);
  // L-shaped blocker at z = 1, facing up (split into triangles internally).
  b.add({{0.1, 0.1, 1},
         {0.4, 0.1, 1},
         {0.4, 0.25, 1},
         {0.25, 0.25, 1},
         {0.25, 0.4, 1},
         {0.1, 0.4, 1}},
        kGrey);
  ExactDirect exact(b.s);
  const auto& lv = b.s.faces[light].vertices;
  Vec3 p0 = lv[0], e1{0, 1, 0}, e2{1, 0, 0};  // s along y, t along x (downward normal)
  auto in_l = [](double s, double t) { return !(s > 0.5 && t > 0.5); };
  auto blockers = faces_except(b.s, light, -1);
  int k = 0;
  for (Vec3 x : {Vec3{0.3, 0.3, 0}, Vec3{0.5, 0.2, 0}, Vec3{0.1, 0.6, 0}, Vec3{0.6, 0.6, 0.2}}) {
    double f = exact.visible_form_factor(x, kUp, -1, light);
    Estimate mc = monte_carlo(x, kUp, p0, e1, e2, blockers, 200000, 5000 + k++, in_l);
    // Four standard errors, as in PenumbraMatchesMonteCarlo.
    EXPECT_LE(std::abs(f - mc.mean), 4 * mc.standard_error + 1e-12)
        << x << " exact " << f << " mc " << mc.mean << " se " << mc.standard_error;
  }
}

TEST(ExactDirect, NonEmittingFaceAsEmitterGivesSameFactor) {
  // visible_form_factor takes any face as the emitter: the factor is geometry
  // only, whether the face emits or not (its candidate occluders are then not
  // precomputed, the same per-query culling applies).
  Builder lit, dark;
  int a = lit.rect_z(-0.5, -0.5, 0.5, 0.5, 2, true, kLight);
  int b = dark.rect_z(-0.5, -0.5, 0.5, 0.5, 2, true, kGrey);
  for (Builder* s : {&lit, &dark}) {
    s->rect_z(-0.2, -0.4, 0.3, 0.1, 1, false, kGrey);
    s->rect_z(-3, -3, 3, 3, 2.5, true, kGrey);
  }
  ExactDirect e1(lit.s), e2(dark.s);
  for (Vec3 x : {Vec3{0, 0, 0}, Vec3{0.4, -0.3, 0}, Vec3{-0.6, 0.2, 0.5}}) {
    double f = e1.visible_form_factor(x, kUp, -1, a);
    EXPECT_GT(f, 0.0);
    // Same computation on the same doubles: identical.
    EXPECT_EQ(e2.visible_form_factor(x, kUp, -1, b), f) << x;
  }
}

TEST(ExactDirect, PointLightVisibleAndBlocked) {
  Builder b;
  int floor = b.rect_z(-4, -4, 4, 4, 0, false, kGrey);
  int ceiling = b.rect_z(-4, -4, 4, 4, 3, true, kGrey);
  b.rect_z(1, 1, 2, 2, 1, false, kGrey);                             // a blocker over (1.5, 1.5)
  b.s.point_lights.push_back({{0, 0, 3}, Rgb{10, 20, 30}, "test"});  // flush on the ceiling
  ExactDirect exact(b.s);
  auto expected = [&](const Vec3& x, const Vec3& n) {
    Vec3 d = b.s.point_lights[0].position - x;
    double r2 = dot(d, d);
    return dot(n, d) / std::sqrt(r2) / r2;
  };
  // Visible: I cos(theta) / r^2; the light lies in the ceiling's plane, which
  // the open segment only touches at its end: not blocked (documented choice).
  for (auto [x, n] : {std::pair{Vec3{0, 0, 0}, kUp}, std::pair{Vec3{-1, 0.5, 0}, kUp},
                      std::pair{Vec3{0.5, -2, 0}, normalize(Vec3{0.3, 0.2, 1})}}) {
    Rgb h = exact.irradiance(x, n, floor);
    double g = expected(x, n);
    // The same three-term formula evaluated in another order: a few ulps,
    // 1e-14 relative.
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(h[c], g * 10 * (c + 1), 1e-14 * g * 10 * (c + 1)) << x;
  }
  // Blocked by the square (from its back side as well as its front).
  EXPECT_EQ(exact.irradiance({2.5, 2.5, 0}, kUp, floor), Rgb::all(0));
  EXPECT_EQ(exact.irradiance({1.6, 1.7, 0.5}, kUp, -1), Rgb::all(0));
  // Above the blocker, facing up: lit.
  EXPECT_GT(exact.irradiance({1.5, 1.5, 1.5}, kUp, -1)[0], 0.0);
  // Light behind the receiver: nothing.
  EXPECT_EQ(exact.irradiance({0, 0, 1}, -kUp, -1), Rgb::all(0));
  // The ceiling as receiver facing down, the light in its plane: cos = 0.
  EXPECT_EQ(exact.irradiance({1, 0, 3}, -kUp, ceiling), Rgb::all(0));
}

TEST(ExactDirect, IrradianceSumsEmittersAndPointLights) {
  Builder b;
  b.s.materials.push_back({"warm", Rgb::all(0), Rgb{3, 2, 1}});
  int floor = b.rect_z(-4, -4, 4, 4, 0, false, kGrey);
  int l1 = b.rect_z(-0.5, -0.5, 0.5, 0.5, 2, true, kLight);
  int l2 = b.rect_z(1, -0.5, 2, 0.5, 1.5, true, 2);
  b.rect_z(0.2, -1, 1.1, 1, 0.8, false, kGrey);
  b.s.point_lights.push_back({{-1, 1, 1}, Rgb{5, 5, 5}, "test"});
  ExactDirect exact(b.s);
  for (Vec3 x : {Vec3{0, 0, 0}, Vec3{0.9, 0.1, 0}, Vec3{-0.5, 0.7, 0}}) {
    Rgb h = exact.irradiance(x, kUp, floor);
    double f1 = exact.visible_form_factor(x, kUp, floor, l1);
    double f2 = exact.visible_form_factor(x, kUp, floor, l2);
    Vec3 d = b.s.point_lights[0].position - x;
    double r2 = dot(d, d), point = 5 * d.z / std::sqrt(r2) / r2;
    Rgb expect = Rgb::all(f1) + Rgb{3, 2, 1} * f2 + Rgb::all(point);
    // Same terms, summed in perhaps another order: 1e-13 relative.
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(h[c], expect[c], 1e-13 * expect[c]) << x;
  }
}

// A Cornell-box-like room of 31 faces: walls, a ceiling light, two boxes and
// a few thin panels.
scene::Scene cornell_like() {
  Builder b;
  const double w = 5.5;
  b.rect_z(0, 0, w, w, 0, false, kGrey);                       // floor
  b.rect_z(0, 0, w, w, w, true, kGrey);                        // ceiling
  b.rect_z(2.1, 2.1, 3.4, 3.4, w - 0.01, true, kLight);        // light
  b.add({{0, 0, 0}, {0, w, 0}, {0, w, w}, {0, 0, w}}, kGrey);  // x = 0 wall, facing +x
  b.add({{w, 0, 0}, {w, 0, w}, {w, w, w}, {w, w, 0}}, kGrey);  // x = w wall
  b.add({{0, w, 0}, {w, w, 0}, {w, w, w}, {0, w, w}}, kGrey);  // back wall
  auto box = [&](double x0, double y0, double x1, double y1, double h) {
    b.rect_z(x0, y0, x1, y1, h, false, kGrey);
    b.add({{x1, y0, 0}, {x1, y1, 0}, {x1, y1, h}, {x1, y0, h}}, kGrey);
    b.add({{x0, y0, 0}, {x0, y0, h}, {x0, y1, h}, {x0, y1, 0}}, kGrey);
    b.add({{x0, y1, 0}, {x0, y1, h}, {x1, y1, h}, {x1, y1, 0}}, kGrey);
    b.add({{x0, y0, 0}, {x1, y0, 0}, {x1, y0, h}, {x0, y0, h}}, kGrey);
  };
  box(1.0, 1.0, 2.4, 2.4, 1.6);
  box(3.0, 2.8, 4.4, 4.2, 3.2);
  box(3.6, 0.8, 4.6, 1.8, 0.8);
  box(0.6, 3.4, 1.6, 4.4, 2.2);
  Rng rng(11);
  while (b.s.faces.size() < 31) {  // small tilted panels in the air
    Vec3 c{1 + 3.5 * rng.uniform(), 1 + 3.5 * rng.uniform(), 2 + 2.5 * rng.uniform()};
    Vec3 u = normalize(Vec3{rng.uniform() - 0.5, rng.uniform() - 0.5, 0.3 * rng.uniform()});
    Vec3 v = normalize(cross(normalize(Vec3{rng.uniform() - 0.5, rng.uniform() - 0.5, 1}), u));
    b.add({c - u * 0.2 - v * 0.2, c + u * 0.2 - v * 0.2, c + u * 0.2 + v * 0.2,
           c - u * 0.2 + v * 0.2},
          kGrey);
  }
  return b.s;
}

std::vector<std::pair<Vec3, Vec3>> floor_points(int count) {
  std::vector<std::pair<Vec3, Vec3>> pts;
  Rng rng(13);
  for (int i = 0; i < count; ++i)
    pts.push_back({{5.5 * rng.uniform(), 5.5 * rng.uniform(), 0}, kUp});
  return pts;
}

TEST(ExactDirect, ThreadSafeAndDeterministic) {
  scene::Scene s = cornell_like();
  ExactDirect exact(s);
  auto pts = floor_points(200);
  std::vector<Rgb> serial(pts.size()), parallel(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i)
    serial[i] = exact.irradiance(pts[i].first, pts[i].second, 0);
  tbb::parallel_for(std::size_t(0), pts.size(), [&](std::size_t i) {
    parallel[i] = exact.irradiance(pts[i].first, pts[i].second, 0);
  });
  // Same computation per point, no shared state: bit-identical.
  for (std::size_t i = 0; i < pts.size(); ++i) EXPECT_EQ(serial[i], parallel[i]) << i;
}

TEST(ExactDirect, ThroughputOnCornellLikeScene) {
  scene::Scene s = cornell_like();
  ASSERT_EQ(s.faces.size(), 31u);
  ExactDirect exact(s);
  auto pts = floor_points(1000);
  auto start = std::chrono::steady_clock::now();
  double checksum = 0;
  int shadowed = 0;
  for (const auto& [x, n] : pts) {
    double h = exact.irradiance(x, n, 0)[0];
    checksum += h;
    double plain = point_polygon_form_factor(x, n, s.faces[2].vertices);
    if (h < plain * (1 - 1e-9)) ++shadowed;
  }
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf(
      "exact direct: %zu points x %zu faces in %.3f s (%.0f points/s), %d shadowed, "
      "checksum %.12g\n",
      pts.size(), s.faces.size(), seconds, pts.size() / seconds, shadowed, checksum);
  EXPECT_GT(shadowed, 100);  // the scene really exercises the occluded path
  // The budget for the default direct mode: well under a minute on one core.
  EXPECT_LT(seconds, 60.0);
}

}  // namespace
}  // namespace penumbra::transport
