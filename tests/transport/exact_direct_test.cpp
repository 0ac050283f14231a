// Tests of exact direct illumination by back-projection (transport/exact_direct).
// Oracles the code did not produce: the closed-form factor of a differential
// area to a parallel rectangle at its corner (Howell's catalogue, B-3), corner
// decompositions of it, and a brute-force Monte Carlo estimate written here
// from scratch (its own sampling, its own ray-polygon test) with its standard
// error.
#include "transport/exact_direct.h"

#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

#include "geometry/lambert.h"
#include "scene/generate.h"
#include "scene/scene.h"
#include "util/rng.h"
#include "support/cli.h"
#include "support/scenes.h"
#include "support/surface_points.h"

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

TEST(ExactDirect, HalfCoveredManySidedLightGivesHalfItsFactor) {
  // A regular 255-gon lamp (radius 1, at z = 2, facing down): projections are
  // clipped to 16 of its cone's 255 sides (kMaxClipSides), a cone around it.
  // The blocker covers y < 0 at z = 1, so from any x with y = 0 on the floor
  // it hides the half of the lamp below y = 0; what is seen is the half
  // y >= 0, whose factor is Lambert's closed form over that half polygon
  // (exact vertices but for the two where the lamp's outline crosses y = 0).
  constexpr int kSides = 255;
  Builder b;
  std::vector<Vec3> lamp, half;
  for (int k = 0; k < kSides; ++k) {
    const double a = -2 * kPi * k / kSides;  // clockwise seen from above: facing down
    lamp.push_back({std::cos(a), std::sin(a), 2});
  }
  const int light = b.add(lamp, kLight);
  b.rect_z(-4, -4, 4, 0, 1, false, kGrey);
  // The half y >= 0, in the lamp's order (facing down as it does): where
  // the edge from vertex 127 (y < 0) to 128 (y > 0) crosses y = 0, the
  // vertices 128 to 254, and vertex 0, (1, 0), on the line.
  const Vec3 p = lamp[127], q = lamp[128];
  half.push_back(p + (q - p) * (p.y / (p.y - q.y)));
  for (int k = 128; k < kSides; ++k) half.push_back(lamp[std::size_t(k)]);
  half.push_back(lamp[0]);
  ExactDirect exact(b.s);
  for (const Vec3 x : {Vec3{0, 0, 0}, Vec3{0.25, 0, 0}, Vec3{-0.6, 0, 0.4}}) {
    const double expected = point_polygon_form_factor(x, kUp, half);
    // The boolean's and the subtraction's vertices on the cut are computed
    // in doubles, and a 130-edge contour sum rounds: 1e-12 relative, where a
    // wrong clip loses or adds whole pieces of the lamp.
    EXPECT_LE(rel_diff(exact.visible_form_factor(x, kUp, -1, light), expected), 1e-12) << x;
    EXPECT_LE(rel_diff(exact.irradiance_in_doubles(x, kUp, -1)[0], expected), 1e-12) << x;
  }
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

// A concave blocker wholly between the receiver and the light is subtracted
// as one projected polygon; the same blocker given as its triangles, separate
// faces, goes through the convex-hull path. A comb (20 teeth, 83 vertices)
// under a triangle light, receivers across its penumbrae and umbrae: the two
// agree to rounding (1e-12 of the unoccluded factor: the polygons' vertices
// are the same doubles, only the boolean's input differs), and the polygon
// path must also match Monte Carlo where the teeth cast their shadows.
TEST(ExactDirect, ConcaveBlockerAsOnePolygonEqualsItsTriangles) {
  std::vector<Vec3> comb;
  const int teeth = 20;
  for (int k = 0; k < teeth; ++k) {  // along x, teeth pointing to +y
    const double x0 = -1 + 2.0 * k / teeth, x1 = x0 + 1.0 / teeth;
    comb.push_back({x0, 0, 1});
    comb.push_back({x1, 0, 1});
    comb.push_back({x1, -0.8, 1});
    comb.push_back({x0 + 2.0 / teeth, -0.8, 1});
  }
  comb.back() = {1, -0.8, 1};
  comb.push_back({1, -1, 1});
  comb.push_back({-1, -1, 1});
  Builder whole, pieces;
  const std::vector<Vec3> tri{{-0.4, -0.9, 2}, {0.5, -0.2, 2}, {0.6, -0.9, 2}};
  const int light = whole.add(tri, kLight);
  pieces.add(tri, kLight);
  const int blocker = whole.add(comb, kGrey);
  ASSERT_GT(whole.s.faces[std::size_t(blocker)].triangles.size(), 60u);
  for (const auto& t : whole.s.faces[std::size_t(blocker)].triangles) {
    const auto& v = whole.s.faces[std::size_t(blocker)].vertices;
    pieces.add({v[std::size_t(t[0])], v[std::size_t(t[1])], v[std::size_t(t[2])]}, kGrey);
  }
  ExactDirect a(whole.s), b(pieces.s);
  Rng rng(17);
  int shadowed = 0;
  const double unoccluded = point_polygon_form_factor({0, -0.5, 0}, kUp, tri);
  for (int i = 0; i < 300; ++i) {
    const Vec3 x{-1.5 + 3 * rng.uniform(), -2 + 2.5 * rng.uniform(), 0};
    const double fa = a.visible_form_factor(x, kUp, -1, light),
                 fb = b.visible_form_factor(x, kUp, -1, light);
    EXPECT_NEAR(fa, fb, 1e-12 * unoccluded) << x;
    if (fa < point_polygon_form_factor(x, kUp, tri) * (1 - 1e-6) && fa > 0) ++shadowed;
  }
  EXPECT_GT(shadowed, 100);  // penumbrae, not only umbra and light
  const auto& lv = whole.s.faces[std::size_t(light)].vertices;
  auto in_triangle = [](double s, double t) { return s + t <= 1; };
  auto blockers = faces_except(whole.s, light, -1);
  int k = 0;
  for (Vec3 x : {Vec3{0.05, -0.6, 0}, Vec3{0.33, -0.4, 0}, Vec3{-0.2, -0.3, 0}}) {
    const double f = a.visible_form_factor(x, kUp, -1, light);
    Estimate mc = monte_carlo(x, kUp, lv[0], lv[1] - lv[0], lv[2] - lv[0], blockers, 200000, 7000 + k++,
                              in_triangle);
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

// ------------------------------------------ culled and plain paths agree

// The plain path (every face tested in turn, the boolean always run) first,
// then each shortcut added in turn, the default last, and the union test
// without the others. The hider cache and the receiver's hidden emitters
// only ever serve the umbra test. Path kCachePath is the default without
// the receiver's hidden emitters (which answer first, before the cache).
constexpr std::size_t kCachePath = 4;
std::vector<ExactDirectOptions> all_paths() {
  std::vector<ExactDirectOptions> out;
  for (int k = 0; k < 7; ++k) {
    ExactDirectOptions o;
    o.bvh_cull = k >= 1 && k != 5;
    o.umbra_test = k >= 2 && k != 5;
    o.union_umbra_test = k >= 3;
    o.hider_cache = k == 4 || k == 6;
    o.receiver_cull = k == 6;
    out.push_back(o);
  }
  return out;
}

using Receiver = test::SurfacePoint;

// Every (receiver, emitting face) factor and every irradiance, under every
// path, must be the same bits as the plain path's: the culling only removes
// faces the plain path rejects, and the umbra test returns the boolean's own
// exact 0 (exact_direct.cpp, "Culling and the umbra test"). Returns the
// counters of the default path, so callers can check the case was exercised.
// Each point's irradiance follows its factors (the counters count both):
// the hider cache then holds, for each emitter, the face that hid it from
// this very point.
ExactDirectCounters expect_paths_agree(const scene::Scene& s, const std::vector<Receiver>& pts,
                                       ExactDirectCounters* cache_path = nullptr) {
  const std::vector<ExactDirectOptions> paths = all_paths();
  std::vector<std::unique_ptr<ExactDirect>> exact;
  for (const ExactDirectOptions& o : paths) exact.push_back(std::make_unique<ExactDirect>(s, o));
  std::vector<int> lights;
  for (int f = 0; f < int(s.faces.size()); ++f)
    if (s.material_of(f).emits()) lights.push_back(f);
  ExactDirectCounters counters;
  int mismatches = 0;
  for (const Receiver& r : pts) {
    for (int e : lights) {
      const double plain = exact[0]->visible_form_factor(r.x, r.n, r.face, e);
      for (std::size_t k = 1; k < paths.size(); ++k) {
        ExactDirectCounters* c = k + 1 == paths.size() ? &counters
                                 : k == kCachePath         ? cache_path
                                                           : nullptr;
        const double f = exact[k]->visible_form_factor(r.x, r.n, r.face, e, c);
        // Bit for bit (EXPECT_EQ would take -0.0 for 0.0).
        if (std::bit_cast<std::uint64_t>(f) != std::bit_cast<std::uint64_t>(plain) &&
            ++mismatches <= 10)
          ADD_FAILURE() << "point " << r.x << " normal " << r.n << " emitter " << e << " path " << k
                        << ": " << f << " against plain " << plain;
      }
    }
    const Rgb plain = exact[0]->irradiance(r.x, r.n, r.face);
    for (std::size_t k = 1; k < paths.size(); ++k) {
      ExactDirectCounters* c = k + 1 == paths.size() ? &counters
                               : k == kCachePath         ? cache_path
                                                         : nullptr;
      const Rgb h = exact[k]->irradiance(r.x, r.n, r.face, c);
      for (int c = 0; c < 3; ++c)
        if (std::bit_cast<std::uint64_t>(h[c]) != std::bit_cast<std::uint64_t>(plain[c]) &&
            ++mismatches <= 10)
          ADD_FAILURE() << "irradiance at " << r.x << " path " << k << " channel " << c << ": "
                        << h[c] << " against plain " << plain[c];
    }
  }
  EXPECT_EQ(mismatches, 0);
  return counters;
}

// Three lights (one tilted, one L-shaped) over a floor, with 400 random
// occluders between: quads and triangles of every size and orientation,
// L-shaped (non-convex, split into triangles) panels, and a few large walls
// whose projections cover whole lights (umbrae). A point light adds the
// segment tests. Receivers on the floor and in the air, tilted.
void random_clutter(Builder& b, std::vector<Receiver>& pts) {
  b.s.materials.push_back({"warm", Rgb::all(0), Rgb{3, 2, 1}});
  const int floor = b.rect_z(-4, -4, 4, 4, 0, false, kGrey);
  b.rect_z(-0.6, -0.6, 0.6, 0.6, 3, true, kLight);
  b.add({{1.5, -1, 2.6}, {1.9, 0.2, 2.9}, {2.7, -0.1, 2.5}, {2.3, -1.3, 2.2}}, 2);  // tilted
  b.add(
      {{-2, 1, 2.8}, {-2, 2, 2.8}, {-1.5, 2, 2.8}, {-1.5, 1.5, 2.8}, {-1, 1.5, 2.8}, {-1, 1, 2.8}},
      kLight);  // L-shaped, facing down
  b.s.point_lights.push_back({{0.3, -0.2, 2.4}, Rgb{5, 6, 7}, "test"});
  Rng rng(31);
  for (int k = 0; k < 400; ++k) {
    Vec3 c{7 * rng.uniform() - 3.5, 7 * rng.uniform() - 3.5, 0.2 + 2.5 * rng.uniform()};
    Vec3 u = normalize(Vec3{rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5});
    Vec3 w = normalize(Vec3{rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5});
    Vec3 v = normalize(cross(w, u));
    double su = 0.03 + 0.3 * rng.uniform(), sv = 0.03 + 0.3 * rng.uniform();
    const int kind = k % 10;
    if (kind < 5) {
      b.add({c - u * su - v * sv, c + u * su - v * sv, c + u * su + v * sv, c - u * su + v * sv},
            kGrey);
    } else if (kind < 8) {
      b.add({c - u * su - v * sv, c + u * su - v * sv, c + v * sv}, kGrey);
    } else if (kind == 8) {
      b.add({c, c + u * su * 2, c + u * su * 2 + v * sv, c + u * su + v * sv,
             c + u * su + v * sv * 2, c + v * sv * 2},
            kGrey);
    } else if (k % 20 == 9) {
      // A large horizontal panel near the lights: it hides whole lights from
      // much of the floor. Every other one has a notch cut in one side (so it
      // is split into triangles, as a wall with a door is), and then often no
      // one triangle hides all of a light that the panel hides.
      const double z = 2.2 + 0.3 * rng.uniform(), w = 0.2 + 0.3 * rng.uniform();
      std::vector<Vec3> panel{{c.x - 1, c.y - 1, z},   {c.x + 1, c.y - 1, z},
                              {c.x + 1, c.y + 1, z},   {c.x + w, c.y + 1, z},
                              {c.x + w, c.y + 0.2, z}, {c.x - w, c.y + 0.2, z},
                              {c.x - w, c.y + 1, z},   {c.x - 1, c.y + 1, z}};
      if (k % 40 == 9) panel = {panel[0], panel[1], panel[2], panel[7]};
      if (k % 80 >= 40) std::reverse(panel.begin(), panel.end());  // facing down
      b.add(panel, kGrey);
    } else {
      b.add({c - u * su - v * sv, c + u * su - v * sv, c + u * su + v * sv, c - u * su + v * sv},
            kGrey);
    }
  }
  for (int k = 0; k < 80; ++k) {
    if (k % 3 == 0) {
      pts.push_back({{8 * rng.uniform() - 4, 8 * rng.uniform() - 4, 0}, kUp, floor});
    } else {
      pts.push_back({{7 * rng.uniform() - 3.5, 7 * rng.uniform() - 3.5, 2.5 * rng.uniform()},
                     normalize(Vec3{rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform()}),
                     -1});
    }
  }
}

TEST(ExactDirect, CulledAndPlainPathsAgreeBitForBitOnRandomClutter) {
  Builder b;
  std::vector<Receiver> pts;
  random_clutter(b, pts);
  ExactDirectCounters cached;
  const ExactDirectCounters c = expect_paths_agree(b.s, pts, &cached);
  // The scene exercises every branch: umbrae cut short, booleans run, and
  // the hierarchy leaves far fewer faces than the 404 per pair.
  EXPECT_GT(c.umbrae, 20u);
  EXPECT_GT(cached.cached_umbrae, 5u);
  EXPECT_GT(c.union_umbrae, 0u);
  EXPECT_GT(c.booleans, 50u);
  EXPECT_LT(double(c.faces_tested), 0.25 * 404 * double(c.pairs));
}

// The subtraction in doubles (irradiance_in_doubles, the mesher's light)
// against the exact boolean: the random clutter above (every kind of
// occluder, umbrae, a concave light, a point light) and the Cornell box's
// floor. They differ by rounding of the pieces' vertices, and by slivers
// that rounding opens between pieces of one face: 1e-12 of the point's
// unoccluded irradiance bounds both with room (measured: at most 6.8e-16).
TEST(ExactDirect, SubtractionInDoublesAgreesWithTheExactBoolean) {
  Builder b;
  std::vector<Receiver> pts;
  random_clutter(b, pts);
  const scene::Scene cornell = scene::load_scene(std::string(PENUMBRA_SOURCE_DIR) + "/scenes/cornell_box.json");
  for (const scene::Scene* s : {static_cast<const scene::Scene*>(&b.s), &cornell}) {
    ExactDirect exact(*s);
    std::vector<Receiver> where = pts;
    if (s == &cornell) {
      where.clear();
      Rng rng(5);
      for (int k = 0; k < 300; ++k)
        where.push_back({{0.5528 * rng.uniform(), 0, 0.5592 * rng.uniform()}, Vec3{0, 1, 0}, 0});
    }
    int partly = 0;
    double worst = 0;
    for (const Receiver& r : where) {
      const Rgb e = exact.irradiance(r.x, r.n, r.face), d = exact.irradiance_in_doubles(r.x, r.n, r.face);
      // The unoccluded light at the point: every emitter's plain factor.
      Rgb plain;
      for (std::size_t f = 0; f < s->faces.size(); ++f)
        if (s->material_of(int(f)).emits() && int(f) != r.face)
          plain += s->material_of(int(f)).exitance *
                   point_polygon_form_factor(r.x, r.n, s->faces[f].vertices);
      for (const scene::PointLight& l : s->point_lights)
        plain += l.intensity * (1 / length_squared(l.position - r.x));
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(d[c], e[c], 1e-12 * plain[c]) << r.x;
        if (plain[c] > 0) worst = std::max(worst, std::abs(d[c] - e[c]) / plain[c]);
      }
      partly += e[0] > 0 && e[0] < 0.999 * plain[0];
    }
    std::printf("in doubles vs exact: %zu points, %d partly lit, worst %.3g of the unoccluded light\n",
                where.size(), partly, worst);
    EXPECT_GT(partly, 20);
  }
}

// irradiance_in_doubles of a batch of points (one walk of the BVH per
// emitter for all of them, exact_direct_search.cpp walk_for_all) must give the
// same bits as asking the points one by one: its walk keeps a superset of
// the faces each point's own search reaches, and each point applies its own
// tests to them. Batches of 1 to 6 points along segments from 1 mm to 2 m
// long (the mesher's five across a strip's column place span up to 2 h =
// max_edge / 8), on the random clutter above and on a generated office
// (walls with door notches, 16 luminaires), with the hider cache on and
// off (off, every umbra is found by the search, so by the shared walk).
// It fails when the walk keeps nodes by the first point's tests alone (the
// farther points of the longer batches then miss occluders: light where
// there is shadow).
TEST(ExactDirect, BatchOfPointsGivesTheSameBitsAsOneByOne) {
  Builder b;
  std::vector<Receiver> clutter;
  random_clutter(b, clutter);
  const scene::Scene office = test::generated_office(1000);
  for (const bool cache : {true, false}) {
    for (const scene::Scene* s : {static_cast<const scene::Scene*>(&b.s), &office}) {
      ExactDirectOptions o;
      o.hider_cache = cache;
      const ExactDirect one_by_one(*s, o), batched(*s, o);
      Rng rng(cache ? 7 : 8);
      const std::vector<Receiver> starts = s == &office ? test::random_surface_points(office, 150, rng) : clutter;
      int mismatches = 0, lit = 0, dark = 0;
      for (std::size_t i = 0; i < starts.size(); ++i) {
        const Receiver& r = starts[i];
        // Along the receiver's plane (a face's points stay on it), of a
        // length from 1 mm to 2 m, 1 to 6 points.
        const Vec3 a = std::abs(r.n.z) < 0.9 ? Vec3{0, 0, 1} : Vec3{1, 0, 0};
        const Vec3 along = normalize(cross(r.n, a));
        const double len = std::pow(10.0, -3 + 3.3 * rng.uniform());
        const std::size_t count = 1 + i % 6;
        std::vector<Vec3> x;
        for (std::size_t k = 0; k < count; ++k)
          x.push_back(r.x + along * (len * double(k) / double(std::max<std::size_t>(count - 1, 1))));
        std::vector<Rgb> h(count);
        batched.irradiance_in_doubles(x.data(), count, r.n, r.face, h.data());
        for (std::size_t k = 0; k < count; ++k) {
          const Rgb single = one_by_one.irradiance_in_doubles(x[k], r.n, r.face);
          dark += single[0] == 0;
          lit += single[0] > 0;
          for (int c = 0; c < 3; ++c)
            if (std::bit_cast<std::uint64_t>(h[k][c]) != std::bit_cast<std::uint64_t>(single[c]) &&
                ++mismatches <= 10)
              ADD_FAILURE() << "batch of " << count << " over " << len << " m, point " << k << " at "
                            << x[k] << " channel " << c << ": " << h[k][c] << " against "
                            << single[c];
        }
      }
      EXPECT_EQ(mismatches, 0);
      // Both lit points and points every light is hidden from among them.
      EXPECT_GT(lit, 50);
      EXPECT_GT(dark, 5);
    }
  }
}

TEST(ExactDirect, UnionUmbraTestOnlyWhereTheBooleanFindsNothing) {
  // Two triangles at z = 1 that tile the square [-1, 1]^2 along its diagonal
  // hide the light (at z = 2, [-0.5, 0.5]^2) from points below together, not
  // one alone. The second faces down, so both run along the diagonal in the
  // same direction and their clipped ends on it are the same doubles: the
  // boolean finds nothing left, and the union test must return its 0. Moved
  // off the diagonal by 1e-9 (then 1e-15, a few ulps), the second leaves a
  // sliver of light through, which the union test must leave to the
  // boolean, bit for bit. Both facing up, the triangles run along the
  // diagonal in opposite directions, are clipped to the culling cone at
  // points that differ by rounding, and leave slivers of about 1e-17 that
  // the boolean finds (the plain path's answer; the union test must not
  // hide them either).
  struct Case {
    double gap;
    bool second_faces_down;
  };
  for (const Case& k : {Case{0, true}, Case{1e-9, true}, Case{1e-15, true}, Case{0, false}}) {
    Builder b;
    const int floor = b.rect_z(-4, -4, 4, 4, 0, false, kGrey);
    const int light = b.rect_z(-0.5, -0.5, 0.5, 0.5, 2, true, kLight);
    b.add({{-1, -1, 1}, {1, -1, 1}, {1, 1, 1}}, kGrey);
    const double g = k.gap;
    if (k.second_faces_down)
      b.add({{1, 1 + g, 1}, {-1, -1 + g, 1}, {-1, 1 + g, 1}}, kGrey);
    else
      b.add({{-1, -1 + g, 1}, {1, 1 + g, 1}, {-1, 1 + g, 1}}, kGrey);
    std::vector<Receiver> pts;
    for (Vec3 x : {Vec3{0, 0, 0}, Vec3{0.1, -0.05, 0}, Vec3{-0.2, 0.25, 0}})
      pts.push_back({x, kUp, floor});
    const ExactDirectCounters c = expect_paths_agree(b.s, pts);
    // Tilted so that the light straddles the receiver's horizon: the union
    // test clips the light to the front half-plane first, as the boolean
    // does. (Here the triangles are clipped to the same horizon in doubles,
    // and the boolean finds a sliver of 1e-17 between the two.)
    expect_paths_agree(b.s, {{{0.05, 0.02, 0.3}, normalize(Vec3{1, 0, 0.2}), -1}});
    ExactDirect plain(b.s, {false, false, false});
    if (!k.second_faces_down) continue;  // agreement is the whole test
    if (k.gap == 0) {
      for (const Receiver& r : pts)
        EXPECT_EQ(plain.visible_form_factor(r.x, r.n, r.face, light), 0.0) << r.x;
      // Each point twice: its factor, then its irradiance.
      EXPECT_EQ(c.union_umbrae, 2 * pts.size());
      EXPECT_EQ(c.booleans, 0u);
    } else {
      // A sliver: positive and tiny (the light's factor is about 0.2).
      for (const Receiver& r : pts) {
        const double f = plain.visible_form_factor(r.x, r.n, r.face, light);
        EXPECT_GT(f, 0.0) << r.x << " gap " << k.gap;
        EXPECT_LT(f, 1e-6) << r.x << " gap " << k.gap;
      }
      EXPECT_EQ(c.union_umbrae, 0u);
      EXPECT_EQ(c.booleans, 2 * pts.size());
    }
  }
}

// The receiver's hidden emitters (ExactDirectOptions::receiver_cull): a
// light 0.2 m square at z = 2 over x in [0.9, 1.1], a panel at z = 1 over
// x <= 1. Seen from a floor point at x0, the light's shadow on the panel's
// plane spans [(x0 + 0.9) / 2, (x0 + 1.1) / 2] (the panel is halfway up):
// the panel hides it for x0 < 0.9 and none of it for x0 > 1.1. A floor
// strip over x in [0, 0.5] is hidden as a whole: after its first point's
// umbra, every other point's 0 comes from the strip's record. A strip over
// x in [0, 2] is only partly hidden: its first points are in the umbra, and
// the panel must not be recorded as hiding the light from all of it, or its
// lit points (x0 >= 1.2) would get 0 instead of Lambert's closed form for
// the unoccluded square (geometry/lambert.h; 1e-12 relative: the two sum
// the same four edge terms in another order, a few ulps). Fails when
// piece_hides_region leaves out the piece's edges or the region's corners.
TEST(ExactDirect, EmitterHiddenFromAWholeReceiverFaceOnly) {
  Builder b;
  const int light = b.rect_z(0.9, -0.1, 1.1, 0.1, 2, true, kLight);
  b.rect_z(-5, -5, 1.0, 5, 1, false, kGrey);  // the panel
  const int hidden = b.rect_z(0, -0.1, 0.5, 0.1, 0, false, kGrey);
  const int partly = b.rect_z(0, 0.3, 2, 0.5, 0, false, kGrey);
  const ExactDirect exact(b.s);
  ExactDirectCounters c;
  for (int k = 0; k <= 20; ++k) {
    const Vec3 x{0.025 * k, 0, 0};
    EXPECT_EQ(exact.visible_form_factor(x, kUp, hidden, light, &c), 0.0) << x;
  }
  // All but the first from the record (the first from the search).
  EXPECT_EQ(c.umbrae, 21u);
  EXPECT_EQ(c.receiver_umbrae, 20u);
  c = {};
  for (int k = 0; k <= 40; ++k) {
    const Vec3 x{0.05 * k, 0.4, 0};
    const double f = exact.visible_form_factor(x, kUp, partly, light, &c);
    if (x.x < 0.85) {
      EXPECT_EQ(f, 0.0) << x;
    } else if (x.x > 1.15) {
      const double plain = point_polygon_form_factor(x, kUp, b.s.faces[std::size_t(light)].vertices);
      EXPECT_NEAR(f, plain, 1e-12 * plain) << x;
      EXPECT_GT(f, 0.0) << x;
    }
  }
  EXPECT_EQ(c.receiver_umbrae, 0u);
  EXPECT_GT(c.umbrae, 10u);
}

// wall_cull (the lit mesher's light: a concave face as a whole answers 0
// where it hides an emitter from a point, a batch or the receiver face)
// against the default subtraction in doubles, point by point, on the random
// clutter (notched panels) and a generated office (walls with door
// notches; points along the receivers' planes, in batches as the mesher
// asks them, then one by one): the same bits, or less light by at most
// 1e-15 of the point's unoccluded light (the slivers of rounding that the
// subtraction in doubles may leave along the triangles' diagonals, about
// 1e-17; a light seen through a door counts far more). Fails when
// polygon_hides_region leaves out the edges of the face (the door's).
TEST(ExactDirect, WallCullAnswersZeroOnlyWhereTheLightIsZero) {
  Builder b;
  std::vector<Receiver> clutter;
  random_clutter(b, clutter);
  const scene::Scene office = test::generated_office(1000);
  ExactDirectOptions o;
  o.wall_cull = true;
  ExactDirectCounters c;
  for (const scene::Scene* s : {static_cast<const scene::Scene*>(&b.s), &office}) {
    const ExactDirect plain(*s), walls(*s, o);
    Rng rng(s == &office ? 17 : 18);
    const std::vector<Receiver> starts =
        s == &office ? test::random_surface_points(office, 300, rng) : clutter;
    int differ = 0, worse = 0;
    for (std::size_t i = 0; i < starts.size(); ++i) {
      const Receiver& r = starts[i];
      const Vec3 a = std::abs(r.n.z) < 0.9 ? Vec3{0, 0, 1} : Vec3{1, 0, 0};
      const Vec3 along = normalize(cross(r.n, a));
      std::vector<Vec3> x;
      for (std::size_t k = 0; k < 5; ++k) x.push_back(r.x + along * (0.05 * double(k)));
      std::vector<Rgb> batch(x.size());
      walls.irradiance_in_doubles(x.data(), x.size(), r.n, r.face, batch.data());
      for (std::size_t k = 0; k < x.size(); ++k) {
        const Rgb one = walls.irradiance_in_doubles(x[k], r.n, r.face, &c);
        const Rgb d = plain.irradiance_in_doubles(x[k], r.n, r.face);
        Rgb unoccluded;
        for (std::size_t f = 0; f < s->faces.size(); ++f)
          if (s->material_of(int(f)).emits() && int(f) != r.face)
            unoccluded += s->material_of(int(f)).exitance *
                          point_polygon_form_factor(x[k], r.n, s->faces[f].vertices);
        for (const Rgb& h : {batch[k], one})
          for (int ch = 0; ch < 3; ++ch) {
            if (std::bit_cast<std::uint64_t>(h[ch]) == std::bit_cast<std::uint64_t>(d[ch])) continue;
            ++differ;
            if (!(h[ch] <= d[ch] && d[ch] - h[ch] <= 1e-15 * unoccluded[ch]) && ++worse <= 10)
              ADD_FAILURE() << "at " << x[k] << " channel " << ch << ": " << h[ch]
                            << " against " << d[ch] << " (unoccluded " << unoccluded[ch] << ")";
          }
      }
    }
    std::printf("wall_cull: %d of the answers differ in some bit, %d by more than a sliver\n",
                differ, worse);
    EXPECT_EQ(worse, 0);
  }
  // The walls answered for many (point, emitter) pairs.
  EXPECT_GT(c.wall_umbrae, 50u);
}

TEST(ExactDirect, CulledAndPlainPathsAgreeBitForBitOnGeneratedOffice) {
  // A generated office of 1,000 faces (16 luminaires and a distant sun; walls
  // with door notches, which are split into triangles; furniture turned by
  // arbitrary angles): random points on random faces.
  const scene::Scene s = test::generated_office(1000);
  Rng rng(41);
  const std::vector<Receiver> pts = test::random_surface_points(s, 100, rng);
  ExactDirectCounters cached;
  const ExactDirectCounters c = expect_paths_agree(s, pts, &cached);
  EXPECT_GT(c.umbrae, 100u);
  EXPECT_GT(cached.cached_umbrae, 10u);
  // Each point's irradiance follows its factors on the same face: the
  // second asks find the emitters that one wall hides from all of it.
  EXPECT_GT(c.receiver_umbrae, 10u);
  EXPECT_GT(c.union_umbrae, 10u);
  EXPECT_GT(c.booleans, 10u);
}

}  // namespace
}  // namespace penumbra::transport
