// Contact and intersection curves (contact.h): faces touching or crossing
// each other give degree-0 segments along their common line. The expected
// segments are written here in closed form from the scenes' parameters
// (footprints of boxes, lines where planes cross), not by the code under
// test.
#include "discontinuity/contact.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "discontinuity/critical.h"
#include "discontinuity/face_bvh.h"
#include "geometry/polygon.h"
#include "scene/scene.h"
#include "support/scenes.h"
#include "util/rng.h"

namespace penumbra::discontinuity {
namespace {

using scene::Scene;

std::vector<CriticalSegment> contacts_of(const Scene& s, ContactStats* stats = nullptr) {
  return contact_segments(s, FaceBvh(s), contact_tolerance(s), stats);
}

std::vector<CriticalSegment> on_face(const std::vector<CriticalSegment>& segs, int face) {
  std::vector<CriticalSegment> out;
  for (const CriticalSegment& c : segs)
    if (c.face == face) out.push_back(c);
  return out;
}

// The segment's end points in world coordinates.
std::pair<Vec3, Vec3> world(const Scene& s, const CriticalSegment& c) {
  const Frame& f = s.faces[std::size_t(c.face)].frame;
  return {f.to_world(c.a), f.to_world(c.b)};
}

// True if the segment is (p, q) in either direction, within `tol`.
bool is_segment(const Scene& s, const CriticalSegment& c, const Vec3& p, const Vec3& q,
                double tol) {
  const auto [a, b] = world(s, c);
  return (length(a - p) <= tol && length(b - q) <= tol) ||
         (length(a - q) <= tol && length(b - p) <= tol);
}

// Every expected segment is found once among `segs` (and nothing else).
void expect_segments(const Scene& s, const std::vector<CriticalSegment>& segs,
                     const std::vector<std::pair<Vec3, Vec3>>& expected, double tol,
                     const std::string& what) {
  EXPECT_EQ(segs.size(), expected.size()) << what;
  for (const auto& [p, q] : expected) {
    int found = 0;
    for (const CriticalSegment& c : segs) found += is_segment(s, c, p, q, tol);
    EXPECT_EQ(found, 1) << what << ": segment " << p << " - " << q;
  }
  for (const CriticalSegment& c : segs) {
    const auto [a, b] = world(s, c);
    bool known = false;
    for (const auto& [p, q] : expected) known = known || is_segment(s, c, p, q, tol);
    EXPECT_TRUE(known) << what << ": unexpected segment " << a << " - " << b << " on face "
                       << c.face << " from face " << c.occluder;
  }
}

// The corners of a box [-hx, hx] x [-hy, hy] x [z0, z1] turned by `angle`
// about the vertical through `centre`, bottom ones first in counter-clockwise
// order seen from above, then the top ones.
std::vector<Vec3> box_corners(const Vec3& centre, double hx, double hy, double z0, double z1,
                              double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  std::vector<Vec3> out;
  for (double z : {z0, z1})
    for (const auto& [x, y] : {std::pair{-hx, -hy}, {hx, -hy}, {hx, hy}, {-hx, hy}})
      out.push_back({centre.x + c * x - s * y, centre.y + s * x + c * y, z});
  return out;
}

// Adds the box of `corners` (box_corners) with outward faces: the four
// sides, the top, and the bottom if `bottom`. Returns the first face.
int add_turned_box(Scene& s, const std::vector<Vec3>& k, bool bottom, int material, int object) {
  const int first = int(s.faces.size());
  for (int i = 0; i < 4; ++i) {
    const int j = (i + 1) % 4;
    test::add_face(
        s, {k[std::size_t(i)], k[std::size_t(j)], k[std::size_t(j + 4)], k[std::size_t(i + 4)]},
        material, object);
  }
  test::add_face(s, {k[4], k[5], k[6], k[7]}, material, object);
  if (bottom) test::add_face(s, {k[3], k[2], k[1], k[0]}, material, object);
  return first;
}

Scene floor_scene(int& white, int& floor) {
  Scene s;
  white = test::add_material(s, "white", Rgb::all(0.5));
  floor = test::add_rect_z(s, -2, 2, -2, 2, 0, true, white, 0);
  return s;
}

// The four bottom edges of a box standing on the floor.
std::vector<std::pair<Vec3, Vec3>> footprint(const std::vector<Vec3>& k) {
  std::vector<std::pair<Vec3, Vec3>> out;
  for (std::size_t i = 0; i < 4; ++i) out.push_back({k[i], k[(i + 1) % 4]});
  return out;
}

// Scene coordinates are of order 1 and every expected point is computed
// with a few operations in doubles: 1e-12 absolute (about 2e-13 of the
// scene's diagonal) is far above their rounding and far below any mistake.
constexpr double kExact = 1e-12;

TEST(Contact, BoxRestingOnTheFloorGivesItsFootprint) {
  for (bool bottom : {false, true}) {
    int white, floor;
    Scene s = floor_scene(white, floor);
    const auto k = box_corners({0.3, -0.2, 0}, 0.4, 0.25, 0, 0.6, 0.35);
    const int first = add_turned_box(s, k, bottom, white, 1);
    const auto segs = contacts_of(s);
    const std::string what = bottom ? "closed box" : "open box";
    // Exactly the four bottom edges on the floor, each from its side face
    // (a bottom face lies in the floor's plane and gives nothing).
    expect_segments(s, on_face(segs, floor), footprint(k), kExact, what);
    for (const CriticalSegment& c : segs) {
      EXPECT_EQ(c.degree, 0);
      EXPECT_EQ(c.kind, CurveKind::kContact);
      EXPECT_EQ(c.emitter, kNoEmitter);
      EXPECT_EQ(c.vertex, -1);
      EXPECT_EQ(c.edge, -1);
    }
    for (const CriticalSegment& c : on_face(segs, floor)) {
      // Its occluder is the side face whose bottom edge it is.
      const int i = c.occluder - first;
      ASSERT_TRUE(i >= 0 && i < 4) << what;
      EXPECT_TRUE(is_segment(s, c, k[std::size_t(i)], k[std::size_t(i + 1) % 4], kExact)) << what;
    }
    // The box's faces get nothing: the floor meets each side face along its
    // bottom edge, a boundary edge, and the box's faces meet each other
    // along shared edges.
    EXPECT_EQ(segs.size(), 4u) << what;
  }
}

TEST(Contact, ThinWallStandingOnTheFloorGivesOneSegmentPerStandingFace) {
  int white, floor;
  Scene s = floor_scene(white, floor);
  // A wall 1.2 long, 2 cm thick, 0.8 high, no bottom face, turned 0.6 rad:
  // its two long faces and two end faces stand on the floor.
  const auto k = box_corners({-0.3, 0.4, 0}, 0.6, 0.01, 0, 0.8, 0.6);
  const int first = add_turned_box(s, k, false, white, 1);
  const auto segs = contacts_of(s);
  expect_segments(s, on_face(segs, floor), footprint(k), kExact, "thin wall");
  for (const CriticalSegment& c : on_face(segs, floor)) {
    const int i = c.occluder - first;
    ASSERT_TRUE(i >= 0 && i < 4);
    EXPECT_TRUE(is_segment(s, c, k[std::size_t(i)], k[std::size_t(i + 1) % 4], kExact));
  }
  EXPECT_EQ(segs.size(), 4u) << "nothing on the wall's own faces";
}

TEST(Contact, SinglePolygonWallStandingOnTheFloor) {
  int white, floor;
  Scene s = floor_scene(white, floor);
  const Vec3 p{-0.7, -0.3, 0}, q{0.9, 0.5, 0};
  const int wall = test::add_face(s, {p, q, q + Vec3{0, 0, 1}, p + Vec3{0, 0, 1}}, white, 1);
  const auto segs = contacts_of(s);
  expect_segments(s, segs, {{p, q}}, kExact, "single wall");
  ASSERT_EQ(segs.size(), 1u);
  EXPECT_EQ(segs[0].face, floor);
  EXPECT_EQ(segs[0].occluder, wall);
}

TEST(Contact, CrossingPlanesGiveTheCrossingOnBothClippedToBoth) {
  for (bool flip : {false, true}) {
    int white, a;
    Scene s = floor_scene(white, a);  // A: [-2, 2]^2, z = 0
    // B: the parallelogram (0.25 + 0.3 z, y, z), y in [-0.5, 2.5], z in
    // [-0.4, 0.6], crossing A's plane along x = 0.25, y in [-0.5, 2.5]:
    // clipped by B below (y = -0.5) and by A above (y = 2).
    auto pt = [](double y, double z) { return Vec3{0.25 + 0.3 * z, y, z}; };
    std::vector<Vec3> bv{pt(-0.5, -0.4), pt(2.5, -0.4), pt(2.5, 0.6), pt(-0.5, 0.6)};
    if (flip) std::reverse(bv.begin(), bv.end());  // facing -x instead of +x
    const int b = test::add_face(s, bv, white, 1);
    const auto segs = contacts_of(s);
    const std::vector<std::pair<Vec3, Vec3>> expected{{{0.25, -0.5, 0}, {0.25, 2, 0}}};
    // Each face reaches through the other's plane on both sides, so each
    // gets the crossing whichever way it faces.
    expect_segments(s, on_face(segs, a), expected, kExact, "on A");
    expect_segments(s, on_face(segs, b), expected, kExact, "on B");
    EXPECT_EQ(segs.size(), 2u);
    for (const CriticalSegment& c : segs) EXPECT_EQ(c.occluder, c.face == a ? b : a);
  }
}

TEST(Contact, BoxLiftedByTenTolerancesTouchesNothing) {
  int white, floor;
  Scene probe = floor_scene(white, floor);
  add_turned_box(probe, box_corners({0.3, -0.2, 0}, 0.4, 0.25, 0, 0.6, 0.35), false, white, 1);
  const double tol = contact_tolerance(probe);
  EXPECT_DOUBLE_EQ(tol, kContactTolerance * probe.diameter());
  struct Case {
    double z0;
    std::size_t on_floor, on_box;
  };
  // The box's diagonal does not change the scene's (the floor spans it), so
  // the tolerance is the same for every case.
  for (const Case& c : {Case{10 * tol, 0, 0}, Case{0.5 * tol, 4, 0}, Case{-0.5 * tol, 4, 0},
                        Case{-10 * tol, 4, 4}}) {
    Scene s = floor_scene(white, floor);
    const auto k = box_corners({0.3, -0.2, 0}, 0.4, 0.25, c.z0, 0.6, 0.35);
    add_turned_box(s, k, false, white, 1);
    const auto segs = contacts_of(s);
    const std::string what = "box bottom at z = " + std::to_string(c.z0 / tol) + " tolerances";
    EXPECT_EQ(on_face(segs, floor).size(), c.on_floor) << what;
    EXPECT_EQ(segs.size() - on_face(segs, floor).size(), c.on_box) << what;
    if (c.on_floor == 0) continue;
    // Within the tolerance the box stands on the floor: its bottom edges,
    // as the floor sees them (its own plane), are the footprint. Sunk by
    // more, its side faces cross the floor along the same lines, and the
    // floor crosses each side face along its width at z = 0 (the part of
    // the side below the floor is in the dark).
    std::vector<std::pair<Vec3, Vec3>> fp;
    for (const auto& [p, q] : footprint(k)) fp.push_back({{p.x, p.y, 0}, {q.x, q.y, 0}});
    // The snapped bottom corners are used as they are (up to 0.5 tol below
    // or above the floor), so the floor-local ends are exact; the sunk
    // box's crossings are interpolated along vertical edges: exact too.
    expect_segments(s, on_face(segs, floor), fp, kExact, what);
    for (const CriticalSegment& seg : segs)
      if (seg.face != floor) {
        const auto [a, b] = world(s, seg);
        EXPECT_NEAR(a.z, 0, kExact) << what;
        EXPECT_NEAR(b.z, 0, kExact) << what;
        EXPECT_NEAR(length(b - a), seg.face % 2 ? 0.8 : 0.5, kExact) << what;
      }
  }
}

TEST(Contact, BoxBelowTheFloorTouchingItFromBehindGivesNothing) {
  for (bool top : {false, true}) {
    int white, floor;
    Scene s = floor_scene(white, floor);
    // The box under the floor, its top at the floor's height: it touches the
    // floor's back, which receives nothing (one-sided faces).
    auto k = box_corners({0.3, -0.2, 0}, 0.4, 0.25, -0.5, 0, 0.35);
    add_turned_box(s, k, true, white, 1);
    if (!top) s.faces.erase(s.faces.begin() + 5);  // the top face, in the floor's plane
    const auto segs = contacts_of(s);
    EXPECT_TRUE(segs.empty()) << (top ? "closed box" : "open box") << ": " << segs.size();
  }
}

// An L-shaped face (2 x 2 less the unit square at (1, 1)) in z = 0, crossed
// by vertical planes: the pieces of each line inside the L.
TEST(Contact, NonConvexReceiverGetsThePiecesInsideIt) {
  struct Case {
    Vec3 p, q;  // the crossing plane's trace on z = 0, from p to q (beyond the L)
    std::vector<std::pair<Vec3, Vec3>> expected;
  };
  const std::vector<Case> cases{
      // x + y = 2.5 crosses both arms and the notch between them.
      {{3, -0.5, 0}, {-0.5, 3, 0}, {{{2, 0.5, 0}, {1.5, 1, 0}}, {{1, 1.5, 0}, {0.5, 2, 0}}}},
      // y = 1.5: the upper arm only.
      {{-1, 1.5, 0}, {3, 1.5, 0}, {{{0, 1.5, 0}, {1, 1.5, 0}}}},
      // x = 0.5: through the corner region, one piece.
      {{0.5, 3, 0}, {0.5, -1, 0}, {{{0.5, 0, 0}, {0.5, 2, 0}}}},
      // y = 1 runs along the notch's lower edge from x = 1 to 2: that part is
      // the L's boundary and is dropped.
      {{-1, 1, 0}, {3, 1, 0}, {{{0, 1, 0}, {1, 1, 0}}}},
  };
  for (const Case& c : cases) {
    int white = 0;
    Scene s;
    white = test::add_material(s, "white", Rgb::all(0.5));
    const int l = test::add_face(
        s, {{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}, {1, 2, 0}, {0, 2, 0}}, white, 0);
    const Vec3 up{0, 0, 1};
    test::add_face(s, {c.p - up, c.q - up, c.q + up, c.p + up}, white, 1);
    const auto segs = contacts_of(s);
    expect_segments(s, on_face(segs, l), c.expected, kExact,
                    "L crossed along " + std::to_string(c.p.x) + "," + std::to_string(c.p.y));
  }
}

TEST(Contact, NonConvexOccluderStandingOnItsLegs) {
  int white, floor;
  Scene s = floor_scene(white, floor);
  // An arch in the plane y = 0.3 (facing -y): legs x in [0, 0.3] and
  // [0.7, 1] on the floor, the opening between them up to z = 0.5. Its
  // bottom edges have extra vertices on them (as merged faces have).
  auto at = [](double x, double z) { return Vec3{x, 0.3, z}; };
  test::add_face(s,
                 {at(0, 0), at(0.1, 0), at(0.2, 0), at(0.3, 0), at(0.3, 0.5), at(0.7, 0.5),
                  at(0.7, 0), at(0.85, 0), at(1, 0), at(1, 1), at(0, 1)},
                 white, 1);
  const auto segs = contacts_of(s);
  expect_segments(s, segs, {{at(0, 0), at(0.3, 0)}, {at(0.7, 0), at(1, 0)}}, kExact, "arch");
}

TEST(Contact, CoplanarFacesGiveNothing) {
  int white, floor;
  Scene s = floor_scene(white, floor);
  test::add_rect_z(s, -0.5, 0.5, -0.5, 0.5, 0, true, white, 1);  // on the floor, same side
  test::add_rect_z(s, 0.2, 0.9, 0.1, 0.6, 0, false, white, 2);   // back to back
  test::add_rect_z(s, 1.5, 2.5, -0.5, 0.5, 0, true, white, 3);   // overlapping its edge
  EXPECT_TRUE(contacts_of(s).empty());
}

// Shadow edges start at the contact lines; after snap_to_contacts they
// start exactly at the contact segments' ends (the footprint's corners),
// which the mesher then sees as one point.
TEST(Contact, ShadowEdgesStartExactlyOnTheFootprint) {
  int white, floor;
  Scene s = floor_scene(white, floor);
  const int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(10));
  const auto k = box_corners({0.024, 0.028, 0}, 0.237, 0.215, 0, 0.5, 0.0);
  add_turned_box(s, k, false, white, 1);
  test::add_rect_z(s, 0.8, 1.2, 0.1, 0.5, 2, false, lamp, 2);
  CriticalStats stats;
  const auto segs = critical_segments(s, {}, &stats);
  EXPECT_EQ(stats.contact_segments, 4u);
  EXPECT_GT(stats.contact_snapped_ends, 0u);
  std::vector<Vec2> corners;
  for (const CriticalSegment& c : segs)
    if (c.kind == CurveKind::kContact) corners.push_back(c.a), corners.push_back(c.b);
  const double tol = contact_tolerance(s);
  int at_corner = 0;
  for (const CriticalSegment& c : on_face(segs, floor)) {
    if (c.kind == CurveKind::kContact) continue;
    for (const Vec2& p : {c.a, c.b})
      for (const Vec2& q : corners)
        if (length(p - q) <= tol) {
          EXPECT_TRUE(p == q) << "shadow edge end " << p << " next to corner " << q;
          at_corner += p == q;
        }
  }
  EXPECT_GT(at_corner, 0) << "the shadow starts at the box's corners";
  // Contact segments are unaffected by the option that turns them off,
  // and the light's own segments are the same either way up to the snap.
  CriticalOptions off;
  off.contact = false;
  CriticalStats stats_off;
  const auto without = critical_segments(s, off, &stats_off);
  EXPECT_EQ(stats_off.contact_segments, 0u);
  EXPECT_EQ(without.size() + 4, segs.size());
  for (const CriticalSegment& c : without) EXPECT_NE(c.kind, CurveKind::kContact);
}

// Random scenes (fixed seeds): turned boxes standing on, sunk into, lifted
// above or just off the floor, and tilted quads crossing things, with an
// area light and a point light. Every contact segment is checked against
// the geometry directly: it lies on both faces' planes, inside both faces
// and where the other face reaches in front of the receiver; and every box
// that touches or crosses the floor has its footprint there.
TEST(Contact, RandomScenesGiveWellFormedSegmentsAndEveryFootprint) {
  std::size_t total = 0;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    Rng rng(seed);
    auto u = [&](double a, double b) { return a + (b - a) * rng.uniform(); };
    int white, floor;
    Scene s = floor_scene(white, floor);
    const int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(10));
    test::add_rect_z(s, u(-1, 0.5), u(0.6, 1), u(-1, 0.5), u(0.6, 1), 2.5, false, lamp, 1);
    s.point_lights.push_back({{u(-1, 1), u(-1, 1), u(1.5, 2)}, Rgb::all(1), "test light"});
    const double tol = kContactTolerance * length(Vec3{4, 4, 0});  // the floor's diagonal
    struct Box {
      std::vector<Vec3> corners;
      int first = -1;
      bool on_floor = false;
    };
    std::vector<Box> boxes;
    // Boxes in the cells of a 3 x 3 grid over [-1.5, 1.5]^2, so that no two
    // overlap and each footprint is inside the floor.
    for (int cell = 0; cell < 9; ++cell) {
      if (rng.uniform() < 0.3) continue;
      const Vec3 c{-1 + (cell % 3) + u(-0.1, 0.1), -1 + (cell / 3) + u(-0.1, 0.1), 0};
      const double r = rng.uniform();
      const double z0 = r < 0.3    ? 0.0
                        : r < 0.45 ? u(-0.9, 0.9) * tol
                        : r < 0.6  ? -u(2, 100) * tol
                        : r < 0.7  ? u(2, 100) * tol
                        : r < 0.85 ? -u(0.01, 0.2)
                                   : u(0.01, 0.3);
      Box b;
      b.corners = box_corners(c, u(0.05, 0.35), u(0.05, 0.35), z0, u(0.25, 0.8), u(0, kPi));
      b.first = add_turned_box(s, b.corners, rng.uniform() < 0.5, white, 10 + cell);
      b.on_floor = z0 <= tol;
      boxes.push_back(b);
    }
    for (int q = int(rng.next() % 4); q > 0; --q) {
      const Vec3 c{u(-1.5, 1.5), u(-1.5, 1.5), u(-0.2, 0.8)};
      const Vec3 e1{u(-0.6, 0.6), u(-0.6, 0.6), u(-0.4, 0.4)};
      const Vec3 e2{u(-0.6, 0.6), u(-0.6, 0.6), u(-0.4, 0.4)};
      if (length(cross(e1, e2)) < 0.05) continue;
      test::add_face(s, {c - e1 - e2, c + e1 - e2, c + e1 + e2, c - e1 + e2}, white, 100 + q);
    }
    CriticalStats stats;
    const auto segs = critical_segments(s, {}, &stats);
    const std::string what = "seed " + std::to_string(seed);
    for (const CriticalSegment& c : segs) {
      ASSERT_TRUE(std::isfinite(c.a.x) && std::isfinite(c.a.y) && std::isfinite(c.b.x) &&
                  std::isfinite(c.b.y))
          << what;
      if (c.kind != CurveKind::kContact) continue;
      ++total;
      EXPECT_EQ(c.degree, 0) << what;
      EXPECT_EQ(c.emitter, kNoEmitter) << what;
      const scene::Face& a = s.faces[std::size_t(c.face)];
      const scene::Face& b = s.faces[std::size_t(c.occluder)];
      EXPECT_GT(length(c.b - c.a), tol) << what;
      // Points along it are on B's plane and inside both faces, within a
      // few tolerances: B's vertices may be up to one tolerance off A's
      // plane (they count as on it), which tilts the line by as much over
      // B's width; 4 tolerances (4e-6 L) is still far below any feature.
      for (double f : {0.0, 0.3, 0.7, 1.0}) {
        const Vec2 pa = c.a + (c.b - c.a) * f;
        const Vec3 x = a.frame.to_world(pa);
        EXPECT_LE(std::abs(b.frame.height(x)), 4 * tol) << what;
        const Vec2 pb = b.frame.to_local(x);
        EXPECT_TRUE(point_in_polygon(b.local, pb) || distance_to_boundary(b.local, pb) <= 4 * tol)
            << what << ": outside its occluder by " << distance_to_boundary(b.local, pb);
        EXPECT_TRUE(point_in_polygon(a.local, pa) || distance_to_boundary(a.local, pa) <= 4 * tol)
            << what << ": outside its face by " << distance_to_boundary(a.local, pa);
      }
      bool in_front = false;
      for (const Vec3& v : b.vertices) in_front = in_front || a.frame.height(v) > tol;
      EXPECT_TRUE(in_front) << what << ": the occluder never reaches in front of the receiver";
    }
    // Footprints: the floor segments made by box faces are exactly the
    // footprints of the boxes that stand on or cross the floor.
    std::vector<CriticalSegment> from_boxes;
    for (const CriticalSegment& c : on_face(segs, floor))
      if (c.kind == CurveKind::kContact && c.occluder >= boxes.front().first &&
          s.faces[std::size_t(c.occluder)].object < 100)
        from_boxes.push_back(c);
    std::vector<std::pair<Vec3, Vec3>> expected;
    for (const Box& b : boxes)
      if (b.on_floor)
        for (const auto& [p, q] : footprint(b.corners))
          expected.push_back({{p.x, p.y, 0}, {q.x, q.y, 0}});
    // 1e-9: the corners of a box sunk by more than the tolerance are
    // interpolated along its vertical edges, exact to rounding; the others
    // are its corners as given.
    if (!boxes.empty()) expect_segments(s, from_boxes, expected, 1e-9, what);
  }
  EXPECT_GT(total, 500u) << "the random scenes exercise contact";
}

// The cost: candidate pairs come from the BVH (a face meets only the faces
// whose bounds reach its plane inside its bounds), not from all pairs. On a
// floor under k x k open boxes, each side face is tested against its two
// neighbours, the top and the floor, the top against its four sides, and the
// floor against the four sides: 24 pairs per box, whatever k (all pairs would
// be about 5 k^2 per face). Lifted off the floor, the floor and the boxes
// stop meeting: 3 per side face and 4 for the top, 16 per box.
TEST(Contact, CandidatePairsPerBoxStayConstantAsTheSceneGrows) {
  for (bool lifted : {false, true}) {
    for (int k : {4, 16, 32}) {
      int white, floor;
      Scene s = floor_scene(white, floor);
      const double cell = 4.0 / k, z = lifted ? 0.01 : 0;
      for (int i = 0; i < k; ++i)
        for (int j = 0; j < k; ++j) {
          const double x = -2 + cell * (i + 0.2), y = -2 + cell * (j + 0.25);
          add_turned_box(s,
                         box_corners({x + 0.25 * cell, y + 0.275 * cell, 0}, 0.25 * cell,
                                     0.275 * cell, z, z + 0.3, 0),
                         false, white, 1 + i * k + j);
        }
      ContactStats stats;
      const auto segs = contacts_of(s, &stats);
      std::cout << "[ contact  ] " << k * k << (lifted ? " lifted" : " resting") << " boxes, "
                << s.faces.size() << " faces: " << stats.pairs << " pairs, " << stats.segments
                << " segments\n";
      EXPECT_EQ(segs.size(), lifted ? 0u : std::size_t(4 * k * k));
      EXPECT_EQ(stats.pairs, std::uint64_t((lifted ? 16 : 24) * k * k));
    }
  }
}

// Proximity curves (proximity_segments): a face hovering parallel close over
// another gives its outline on it, and the outline offset 4, 2 and 1 gaps
// out and in (kProximityStrip, halved down to kProximityInnermostRing),
// clipped to the receiver's interior. Expected
// segments from the scene's parameters.
std::vector<std::pair<Vec3, Vec3>> square_ring(double half, double z) {
  const Vec3 k[4] = {{-half, -half, z}, {half, -half, z}, {half, half, z}, {-half, half, z}};
  std::vector<std::pair<Vec3, Vec3>> out;
  for (int i = 0; i < 4; ++i) out.push_back({k[i], k[(i + 1) % 4]});
  return out;
}

std::vector<CriticalSegment> proximity_of(const Scene& s) {
  return proximity_segments(s, FaceBvh(s), contact_tolerance(s));
}

TEST(Proximity, HoveringSquareGivesItsOutlineAndRingsOneTwoAndFourGapsOutAndIn) {
  for (bool facing_down : {true, false}) {
    SCOPED_TRACE(facing_down ? "facing down" : "facing up");
    int white = 0, floor = 0;
    Scene s = floor_scene(white, floor);
    const double gap = 0.005;
    test::add_rect_z(s, -0.5, 0.5, -0.5, 0.5, gap, !facing_down, white, 1);
    const auto segs = proximity_of(s);
    std::vector<std::pair<Vec3, Vec3>> expected;
    for (double half : {0.5, 0.5 + 4 * gap, 0.5 - 4 * gap, 0.5 + 2 * gap, 0.5 - 2 * gap, 0.5 + gap, 0.5 - gap})
      for (const auto& e : square_ring(half, 0)) expected.push_back(e);
    expect_segments(s, on_face(segs, floor), expected, kExact, "floor");
    EXPECT_TRUE(on_face(segs, 1).empty());  // the floor is behind the square's back or front
    for (const CriticalSegment& c : segs) {
      EXPECT_EQ(c.kind, CurveKind::kProximity);
      EXPECT_EQ(c.occluder, 1);
    }
  }
}

// Too far (the limit is 2% of the smaller face's diameter, here 1.414 m:
// 2.8 cm) at some vertex, tilted too steeply, touching, behind the receiver
// or lying on it: nothing.
TEST(Proximity, FarTiltedBehindOrTouchingGivesNothing) {
  int white = 0, floor = 0;
  {
    Scene s = floor_scene(white, floor);
    test::add_rect_z(s, -0.5, 0.5, -0.5, 0.5, 0.03, false, white, 1);
    EXPECT_TRUE(proximity_of(s).empty()) << "3 cm up";
  }
  {
    Scene s = floor_scene(white, floor);
    test::add_rect_z(s, -0.5, 0.5, -0.5, 0.5, 0.02, false, white, 1);
    EXPECT_EQ(proximity_of(s).size(), 28u) << "2 cm up";  // the outline and six rings
  }
  {
    // Tilted within kProximityTiltSine (0.05) and under the limit
    // everywhere but one corner: 3 cm up at x = 0.5.
    Scene s = floor_scene(white, floor);
    test::add_face(s, {{-0.5, -0.5, 0.005}, {0.5, -0.5, 0.03}, {0.5, 0.5, 0.03}, {-0.5, 0.5, 0.005}}, white, 1);
    EXPECT_TRUE(proximity_of(s).empty()) << "tilted, 3 cm up at one end";
  }
  {
    // A strip 1 m long and 0.2 m wide, tilted across its width by a sine
    // of 0.08: its heights (2 mm to 1.8 cm) stay under the limit (2% of its
    // diameter, 2.04 cm), but it stands too steeply (kProximityTiltSine).
    Scene s = floor_scene(white, floor);
    const double c = std::sqrt(1 - 0.08 * 0.08), h = 0.002 + 0.2 * 0.08;
    test::add_face(s, {{-0.5, -0.1, 0.002}, {0.5, -0.1, 0.002}, {0.5, -0.1 + 0.2 * c, h}, {-0.5, -0.1 + 0.2 * c, h}},
                   white, 1);
    EXPECT_TRUE(proximity_of(s).empty()) << "tilted by a sine of 0.08";
  }
  {
    // One corner touching the floor: contact, not proximity.
    Scene s = floor_scene(white, floor);
    test::add_face(s, {{-0.5, -0.5, 0}, {0.5, -0.5, 0.01}, {0.5, 0.5, 0.02}, {-0.5, 0.5, 0.01}}, white, 1);
    EXPECT_TRUE(proximity_of(s).empty()) << "one corner on the floor";
  }
  {
    Scene s = floor_scene(white, floor);
    test::add_rect_z(s, -0.5, 0.5, -0.5, 0.5, -0.005, false, white, 1);
    EXPECT_TRUE(on_face(proximity_of(s), floor).empty()) << "under the floor";
  }
  {
    Scene s = floor_scene(white, floor);
    test::add_rect_z(s, -0.5, 0.5, -0.5, 0.5, 0, false, white, 1);
    EXPECT_TRUE(proximity_of(s).empty()) << "on the floor";
  }
}

// A square tilted about the y axis, its gap g0 = 2 mm at x = -0.5 and
// g1 = 6 mm at x = 0.5 (a sine of 0.004): the outline is the square, and
// each ring vertex is its corner moved m local gaps out (or in) along both
// axes, since a mitred corner of a square lies at the offset from both
// edges. So the rings are the trapezoids with corners
// (-(0.5 + m g0), +-(0.5 + m g0)) and (0.5 + m g1, +-(0.5 + m g1)),
// m = 4, 2, 1 outside and -4, -2, -1 inside: the strip widens along the
// edges as the gap does.
TEST(Proximity, TiltedSquareGivesRingsOneTwoAndFourLocalGapsOutAndIn) {
  int white = 0, floor = 0;
  Scene s = floor_scene(white, floor);
  const double g0 = 0.002, g1 = 0.006;
  test::add_face(s, {{-0.5, -0.5, g0}, {0.5, -0.5, g1}, {0.5, 0.5, g1}, {-0.5, 0.5, g0}}, white, 1);
  const auto segs = proximity_of(s);
  std::vector<std::pair<Vec3, Vec3>> expected;
  for (double gaps : {0.0, 4.0, -4.0, 2.0, -2.0, 1.0, -1.0}) {
    const double l = 0.5 + gaps * g0, r = 0.5 + gaps * g1;
    const Vec3 k[4] = {{-l, -l, 0}, {r, -r, 0}, {r, r, 0}, {-l, l, 0}};
    for (int i = 0; i < 4; ++i) expected.push_back({k[i], k[(i + 1) % 4]});
  }
  // Rounding only: the ring corners are a few operations on coordinates of
  // order 1 (the face's frame, the mitre), so 1e-12 of the scene.
  expect_segments(s, on_face(segs, floor), expected, kExact, "floor");
  EXPECT_TRUE(on_face(segs, 1).empty());
  for (const CriticalSegment& c : segs) {
    EXPECT_EQ(c.kind, CurveKind::kProximity);
    EXPECT_EQ(c.degree, 1);
    EXPECT_EQ(c.occluder, 1);
  }
}

// A square hanging over the receiver's edge: only the parts inside it.
TEST(Proximity, RingsAreClippedToTheReceiversInterior) {
  Scene s;
  const int white = test::add_material(s, "white", Rgb::all(0.5));
  const int floor = test::add_rect_z(s, -2, 2, -2, 2, 0, true, white, 0);
  const double gap = 0.005;
  test::add_rect_z(s, 1.5, 2.5, -0.5, 0.5, gap, false, white, 1);
  const auto segs = on_face(proximity_of(s), floor);
  std::vector<std::pair<Vec3, Vec3>> expected;
  for (double d : {0.0, 4 * gap, -4 * gap, 2 * gap, -2 * gap, gap, -gap}) {
    const double x0 = 1.5 - d, y0 = -0.5 - d, y1 = 0.5 + d;
    expected.push_back({{x0, y0, 0}, {2, y0, 0}});
    expected.push_back({{x0, y0, 0}, {x0, y1, 0}});
    expected.push_back({{x0, y1, 0}, {2, y1, 0}});
  }
  expect_segments(s, segs, expected, kExact, "floor");
}

}  // namespace
}  // namespace penumbra::discontinuity
