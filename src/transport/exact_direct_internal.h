// The parts of the exact direct light (exact_direct.h) that its files share:
// the kernels, the per-face and per-emitter data and the face BVH
// (ExactDirect::Impl, built in exact_direct_data.cpp), the culling
// half-spaces and the BVH's node tests (exact_direct_search.cpp), the
// per-thread buffers, and the polygon operations of the back-projection:
// convex hulls and clipping (exact_direct_hulls.cpp), the union umbra test
// (exact_direct_union.cpp) and the exact boolean (exact_direct_boolean.cpp).
// The queries themselves are exact_direct.cpp's, the point lights'
// visibility exact_direct_point_lights.cpp's. Included by those files only:
// it brings in CGAL's exact kernels.
#pragma once

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_set_2.h>
#include <CGAL/Polygon_with_holes_2.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <optional>
#include <vector>

#include "discontinuity/face_bvh.h"
#include "geometry/polygon.h"
#include "geometry/vec.h"
#include "transport/exact_direct.h"

namespace penumbra::transport::backprojection {

using Exact = CGAL::Exact_predicates_exact_constructions_kernel;
using ExactPoint2 = Exact::Point_2;
using ExactPolygon2 = CGAL::Polygon_2<Exact>;
using ExactPolygonWithHoles2 = CGAL::Polygon_with_holes_2<Exact>;
using ExactPolygonSet2 = CGAL::Polygon_set_2<Exact>;
// Exact predicates on double input suffice for the segment-polygon tests of
// point lights: they construct nothing.
using Filtered = CGAL::Exact_predicates_inexact_constructions_kernel;
using FilteredPoint3 = Filtered::Point_3;
// The convex hulls of projected pieces and the umbra test take doubles and
// construct nothing either: exact predicates on the filtered kernel decide
// them, and the exact kernel is only used for the boolean.
using FilteredPoint2 = Filtered::Point_2;

// The culling cone is built on the emitter's convex hull pushed outward by this
// fraction of its size: projections of occluders are clipped to that cone, so
// a blocker wider than the pyramid projects to a polygon that covers the emitter
// with room to spare, and the exact difference is then exactly empty (full
// umbra is exactly 0, not a sliver of rounding error).
constexpr double kConeMargin = 1e-3;

// Projections are clipped to at most this many of the cone's sides, and the
// BVH's nodes tested against as many (EmitterData::clip_sides): a 255-gon
// lamp's cone has 255, and a piece wider than the cone came out of them a
// 255-gon, whose hull the subtraction then cut the lamp by, edge by edge.
// A subset of the sides bounds a cone that contains the whole cone, so the
// clipped projection still covers all of the emitter that the piece's
// projection covers, and no more of it; the faces are still tested against
// every side.
constexpr int kMaxClipSides = 16;

// A BVH node is culled against a half-space dot(p - x, m) + c > 0 only if the
// largest value over its box, computed in doubles, is below -kCullMargin *
// (4 R |m|_1 + |c|), R bounding every coordinate of the scene and of x. That
// bound (centre and half-extent of the box, a dot product, a sum) and the
// face's per-vertex test (a difference, a dot product, a sum) are a few sums
// of products of numbers at most 2R (times |m|); their rounding errors
// together stay below 40 * 2^-53 * (4 R |m|_1 + |c|), about 4.4e-15 of it.
// The margin is over 10^4 times that, and costs nothing measurable in
// culling.
constexpr double kCullMargin = 1e-10;

// The shaft tests of piece_hides_region and polygon_hides_region: every
// distance they compare (a region's corners and the base's from the
// occluder's plane, the base from a point's tangent plane, the crossings
// from the occluder's edges) must exceed kRegionMargin times the scene's
// largest coordinate R, far above the rounding of the per-point tests
// (about 1e-16 R) and far below any feature of a scene. The receiver face's
// region is its bounds pushed out by kRegionSlack R (half of which a point
// may stray out by and still be answered from it). And the base's push,
// kConeMargin of the emitter's size, must exceed kBaseReach times the
// distance from the region to the base: the per-point projection's
// rounding is about 1e-15 of that distance.
constexpr double kRegionMargin = 1e-8;
constexpr double kRegionSlack = 1e-9;
constexpr double kBaseReach = 1e-9;

struct FaceData {
  Bounds3 bounds;
  // Convex pieces covering the face: the face itself when it is convex, its
  // triangles otherwise. Clipping a convex piece by planes keeps it convex and
  // simple, which a clipped non-convex polygon need not be.
  std::vector<std::vector<Vec3>> pieces;
  // Per piece, three of its vertices spanning its plane (largest triangle), for
  // the exact edge-on test.
  std::vector<std::array<Vec3, 3>> piece_planes;
};

struct EmitterData {
  int face = -1;
  // Convex hull of the emitter pushed outward (see kConeMargin), in 3-D, counter-
  // clockwise seen from the emitter's front.
  std::vector<Vec3> cone_base;
  // The sides (edge i of cone_base: vertices i and i + 1) projections are
  // clipped by and the BVH's nodes tested against: all of them up to
  // kMaxClipSides, otherwise that many spread around the hull, if their
  // outward normals leave no gap of 150 degrees or more (so that they bound
  // a cone around the emitter), else all.
  std::vector<int> clip_sides;
  Bounds3 bounds;
  double lo_x = 0, lo_y = 0, hi_x = 0, hi_y = 0;  // 2-D bounds in the emitter frame
  // The emitter in its frame, counter-clockwise, for the union umbra test
  // when it is convex (exact orientations; its consecutive repeated vertices
  // dropped, as for the boolean); empty otherwise, and the test is skipped.
  std::vector<Vec2> convex_polygon;
  // With convex_polygon: the emitter's local polygon as it is (repeated
  // vertices kept), counter-clockwise, if of positive area (signed_area):
  // the one piece the subtraction in doubles starts from when all of the
  // emitter is in front of x; empty otherwise.
  std::vector<Vec2> local_ccw;
  // Faces with some vertex strictly in front of the emitter's plane: the only
  // ones that can come between it and a point that sees it. Precomputed for
  // emitting faces only (O(emitters x faces) bits); for a face that does not
  // emit, every face is a candidate and the per-query tests do the culling.
  bool has_candidates = false;
  std::vector<bool> is_candidate;
};

// An affine function dot(p - x, m) + c whose positive side a face must reach
// (some vertex with value > 0) to pass a whole-face test; `margin` as in
// kCullMargin.
struct HalfSpace {
  Vec3 m;
  double c = 0, margin = 0;
};

inline HalfSpace half_space(const Vec3& m, double c, double r) {
  const double m1 = std::abs(m.x) + std::abs(m.y) + std::abs(m.z);
  return {m, c, kCullMargin * (4 * r * m1 + std::abs(c))};
}

// False only if no point of `b` is within the margin of the positive side.
inline bool box_reaches(const Bounds3& b, const Vec3& x, const HalfSpace& h) {
  const Vec3 centre = (b.lo + b.hi) * 0.5, e = (b.hi - b.lo) * 0.5;
  const double top = dot(centre - x, h.m) +
                     (std::abs(h.m.x) * e.x + std::abs(h.m.y) * e.y + std::abs(h.m.z) * e.z) + h.c;
  return !(top < -h.margin);
}

inline double max_abs_coordinate(const Vec3& p) {
  return std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)});
}

// ---- The search for the occluders (exact_direct_search.cpp).

// The inward normals of the culling cone's side planes seen from x (apex
// x, base: the pushed-out hull of the emitter), one per edge of the base.
void cone_sides(const EmitterData& ed, const Vec3& x, std::vector<Vec3>& side);

// The BVH's node tests for the search from x (normal n) towards the
// emitter (frame ef, data ed, cone sides `side` from x): the whole-face
// tests of project_face as half-spaces a box must reach (box_reaches),
// beside the pyramid's bounds. `extent`: Impl::scene_extent.
void node_tests(const Frame& ef, const EmitterData& ed, const Vec3& x, const Vec3& n, double extent,
                const std::vector<Vec3>& side, std::vector<HalfSpace>& out);

// Whether the convex piece `piece` of a face (its plane spanned by
// `plane`, spanning_triangle) hides the whole culling cone base of `ed`
// from every point of conv(region[0, count)) whose tangent plane has the
// normal n, with margins of `margin` (a length) beyond the rounding of
// the per-point test: then, from any such point x, the piece passes every
// whole-face test, its clipped projection covers the base, and so the
// emitter, and the umbra test answers 0 (exact_direct.cpp, "The receiver's
// hidden emitters"). Conservative: false when in doubt.
bool piece_hides_region(const std::vector<Vec3>& piece, const std::array<Vec3, 3>& plane,
                        const EmitterData& ed, const Vec3* region, std::size_t count,
                        const Vec3& n, double margin);

// The same for a whole face (its polygon, concave or not, in its frame):
// whether the face hides the base from every point of conv(region), with
// the margins of piece_hides_region. A concave face is cut into convex
// pieces for the per-point tests, whose projections meet along shared
// diagonals that rounding may pull apart: from x, the subtraction in
// doubles then answers 0, or a sliver of about 1e-17 of the light
// (ExactDirectOptions::wall_cull).
bool polygon_hides_region(const scene::Face& face, const EmitterData& ed, const Vec3* region,
                          std::size_t count, const Vec3& n, double margin);

// A projected piece that survived culling: its exact convex hull, whose
// vertices are shadow_points[first, first + count), counter-clockwise.
struct Shadow {
  int face = 0, piece = 0;
  std::uint32_t first = 0, count = 0;
};

// Buffers of one thread's queries, kept between calls.
// A concave face's projection as one simple polygon (see project_face):
// shadow_points[first, first + count), counter-clockwise.
struct WholeShadow {
  int face = 0;
  std::uint32_t first = 0, count = 0;
};

struct Scratch {
  std::vector<Vec3> side, rel, clipped;
  std::vector<double> dist;
  std::vector<Vec2> projected, shadow_points;
  std::vector<Shadow> shadows;
  std::vector<WholeShadow> wholes;
  std::vector<FilteredPoint2> simple_check;
  std::vector<FilteredPoint2> hull_in, hull_out;
  std::vector<HalfSpace> cone;
  std::vector<std::vector<Vec2>> left, next;  // the subtraction in doubles' pieces
  std::vector<std::vector<Vec2>> running;     // the search's own, with wall_cull
  std::vector<Vec3> contour;
};

// ---- The union umbra test: is the emitter covered by the union of the
// projected pieces, although no single one covers it? (A wall with a door
// notch is split into triangles; their projections tile it, so together they
// hide a light that none hides alone.) Exact: what is left of the emitter is
// kept as convex pieces with exact (lazy) vertices, and each hull is
// subtracted by cutting the pieces along its edges' lines, which needs only
// the orientation predicate and segment-line intersections.

using ExactSegment2 = Exact::Segment_2;
using ExactLine2 = Exact::Line_2;
using ConvexPiece = std::vector<ExactPoint2>;  // counter-clockwise, positive area

// Most pieces the test keeps before it gives up (the boolean then decides).
constexpr std::size_t kMaxUnionPieces = 64;
// Most pieces the subtraction in doubles keeps before the exact path decides.
constexpr std::size_t kMaxDoublePieces = 512;

struct Box2 {
  double lo_x, lo_y, hi_x, hi_y;
};

// The bounds of points in doubles.
inline Box2 box_of(const Vec2* p, std::size_t count) {
  Box2 b{INFINITY, INFINITY, -INFINITY, -INFINITY};
  for (std::size_t k = 0; k < count; ++k) {
    b.lo_x = std::min(b.lo_x, p[k].x), b.hi_x = std::max(b.hi_x, p[k].x);
    b.lo_y = std::min(b.lo_y, p[k].y), b.hi_y = std::max(b.hi_y, p[k].y);
  }
  return b;
}

// Whether two boxes have no interior in common.
inline bool disjoint(const Box2& a, const Box2& b) {
  return a.hi_x <= b.lo_x || a.lo_x >= b.hi_x || a.hi_y <= b.lo_y || a.lo_y >= b.hi_y;
}

// Where a convex piece lies against the line through a and b.
enum class Cut {
  kLeft,   // no vertex strictly right: all of it on the closed left
  kRight,  // no vertex strictly left
  kBoth,   // the line crosses its interior: both parts have positive area
};

// ---- Hulls and clipping of the projected pieces (exact_direct_hulls.cpp).

inline FilteredPoint3 filtered(const Vec3& p) { return {p.x, p.y, p.z}; }

// The convex hull of `pts` with exact predicates (CGAL's default algorithm:
// the same vertices in the same order as the exact-constructions kernel would
// give on the same doubles, since only predicates decide it), appended to
// `out`; returns how many vertices (fewer than 3: no area, edge-on).
std::size_t filtered_hull(const std::vector<Vec2>& pts, std::vector<FilteredPoint2>& in,
                          std::vector<FilteredPoint2>& hull, std::vector<Vec2>& out);

// True if the closed convex polygon `hull` (counter-clockwise, at least three
// vertices, not all collinear) contains every point of `pts`: exact.
bool hull_contains_all(const Vec2* hull, std::size_t count, const std::vector<Vec2>& pts);

// Andrew's monotone chain on doubles; only used for the (conservative) culling
// cone, so inexact predicates are harmless there.
std::vector<Vec2> convex_hull_double(std::vector<Vec2> p);

std::array<Vec3, 3> spanning_triangle(const std::vector<Vec3>& piece);

// A coordinate of an exact point as a double: the lazy kernel's interval
// midpoint when the interval is already as tight as rounding a coordinate of
// magnitude `scale` (the emitter's size) would be (about 99% of calls in the
// tests), the exact value rounded otherwise. (CGAL::to_double on a lazy
// number only promises a relative precision of 1e-5 by default.)
double to_double_tight(const Exact::FT& v, double scale);

// The exact boolean (exact_direct_boolean.cpp): the visible factor of the
// emitter `ed` (local polygon `emitter_local` in frame `ef`) from x, normal
// n, given the projected pieces' hulls `shadows` (their points in
// shadow_points, in face order) and the concave faces' whole projections
// `wholes`, which stand for their pieces (sorted here by face). any_behind:
// some emitter vertex lies behind x's tangent plane.
double boolean_factor(const Vec3& x, const Vec3& n, const Frame& ef, const EmitterData& ed,
                      const std::vector<Vec2>& emitter_local, bool any_behind,
                      const std::vector<Shadow>& shadows, const std::vector<Vec2>& shadow_points,
                      std::vector<WholeShadow>& wholes);

// The exact convex hull of points given in doubles, as a counter-clockwise
// polygon; empty when the points span no area (an occluder seen edge-on).
ExactPolygon2 exact_hull(const std::vector<Vec2>& pts);

// Sutherland-Hodgman against the half-plane a + b*q.x + c*q.y >= 0 (convex in,
// convex out).
std::vector<Vec2> clip_half_plane(const std::vector<Vec2>& poly, double a, double b, double c);

// clip_polygon (geometry/polygon.h) in place, with the same arithmetic on the
// same doubles (so the same vertices), without a new vector per plane, and
// without copying when every vertex is kept (clip_polygon then returns the
// polygon itself).
void clip_in_place(std::vector<Vec3>& poly, std::vector<Vec3>& scratch, std::vector<double>& dist,
                   const Vec3& point, const Vec3& normal);

// x's tangent plane meets the emitter plane in the line
//   a + b q.x + c q.y = 0  (q in the emitter frame);
// the side in front of x, as a large convex polygon around the emitter (empty
// if none of that polygon is in front).
ExactPolygon2 front_polygon(const Vec3& x, const Vec3& n, const Frame& ef, const EmitterData& ed);

// ---- The union umbra test (exact_direct_union.cpp).

// Cuts the convex piece `p` by the line (a, b); with kBoth, `left` and `right`
// get the two parts (convex, counter-clockwise, positive area).
Cut cut_piece(const ConvexPiece& p, const ExactPoint2& a, const ExactPoint2& b, ConvexPiece& left,
              ConvexPiece& right, std::vector<CGAL::Orientation>& side);

// Subtracts the closed convex polygon `hull` (counter-clockwise) from the
// convex piece `p`, appending what is left (convex pieces of positive area,
// whose union is p minus the interior of hull) to `out`.
void subtract_hull(const ConvexPiece& p, const std::vector<ExactPoint2>& hull,
                   std::vector<ConvexPiece>& out);

// The same subtraction in doubles (ExactDirect::irradiance_in_doubles): the
// convex piece `p` (counter-clockwise) minus the convex hull `hull`, as
// convex pieces appended to `out`; parts thinner than rounding are dropped
// with the sign test (a vertex within `eps` of a cutting line is on it).
void subtract_hull_doubles(const std::vector<Vec2>& p, const Vec2* hull, std::size_t count,
                           double eps, std::vector<std::vector<Vec2>>& out);

// The polygon without consecutive repeated vertices, counter-clockwise, if it
// is convex with positive area (exact orientations of consecutive vertices,
// all of one sign or zero, not all zero: for a simple polygon, as validation
// guarantees, that is convexity); empty otherwise.
std::vector<Vec2> exactly_convex_ccw(const std::vector<Vec2>& poly);

// True if the emitter (convex pieces `emitter`) minus the union of `hulls`
// has no area. False if it has, or if the pieces grow past kMaxUnionPieces.
bool union_covers(std::vector<ConvexPiece> left, const std::vector<std::vector<ExactPoint2>>& hulls,
                  const std::vector<Box2>& hull_boxes);

}  // namespace penumbra::transport::backprojection

namespace penumbra::transport {

// What the constructor precomputes (exact_direct_data.cpp).
struct ExactDirect::Impl {
  std::vector<backprojection::FaceData> faces;
  std::vector<backprojection::EmitterData> emitters;
  std::optional<discontinuity::FaceBvh> tree;  // over the faces' boxes
  double scene_extent = 0;                     // the largest absolute coordinate of any vertex
  // Tells the threads' hider caches (ExactDirectOptions::hider_cache) of
  // different instances apart.
  std::uint64_t id = 0;
};

// Several points of one face (irradiance_in_doubles of a batch) and, for
// the emitter at hand, the faces a search from any of them could reach:
// the BVH walked once, keeping a node when, for each test, it passes that
// test of some point (walk_for_all).
struct ExactDirect::SharedWalk {
  const Vec3* x = nullptr;
  std::size_t count = 0;
  Vec3 n;
  int emitter = -1;
  bool walked = false;                           // `faces` found for this emitter
  std::vector<int> faces;                        // in the order the walk met them
  std::vector<backprojection::HalfSpace> tests;  // the points' node tests, point by point
  std::vector<backprojection::HalfSpace> one;    // one point's
  std::vector<Vec3> side;
};

}  // namespace penumbra::transport
