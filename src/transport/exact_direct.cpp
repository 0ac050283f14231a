// Exact direct illumination by back-projection (T. Nishita and E. Nakamae,
// "Half-tone representation of 3-D objects illuminated by area sources or
// polyhedron sources", COMPSAC 1983; G. Drettakis and E. Fiume, "A fast shadow
// algorithm for area light sources using backprojection", SIGGRAPH 1994,
// section 3; docs/conventions.md, "Direct light").
//
// For a receiver point x and an emitter E:
//   1. E is clipped to x's front half-space (exactly, in 2-D).
//   2. Every face that can lie between x and E is cut into convex pieces, each
//      piece clipped (in doubles, coordinates relative to x) to the part of the
//      pyramid (x, E) strictly between x and E's plane, and projected centrally
//      from x onto E's plane. A convex piece that does not reach x's level
//      projects to a convex polygon; we take the exact convex hull of the
//      projected vertices (CGAL, exact predicates), which is always a valid
//      simple polygon even when rounding has disturbed the projection.
//   3. In E's face-local frame the union of the projections is subtracted from
//      E with CGAL's Boolean_set_operations_2 on the exact-constructions kernel.
//      A concave face wholly between x's level and E's plane, in front of x,
//      enters the boolean as its one projected polygon instead of its pieces'
//      hulls, when the projected doubles are still a simple polygon: the
//      pieces share diagonals that rounding pulls apart by ulps, and the
//      sweep and the union test below paid for every sliver between them (a
//      20-tooth comb: half the time of its shadow).
//   4. Lambert's contour formula over the boundaries of what is left (outer
//      boundaries counter-clockwise, holes clockwise, so the linear contour sum
//      gives outer minus holes directly) is the visible form factor.
//
// Culling and the umbra tests. Neither changes a bit of
// any answer (tests/transport/exact_direct_test.cpp compares them with the
// plain path, ExactDirectOptions all false).
//   - Culling. Step 2 needs the faces that can lie in the shaft of (x, E); a
//     face reaches the projection only if it passes the whole-face tests (its
//     bounds meet the shaft's bounds, it reaches in front of E's plane, below
//     x's level, in front of x and inside every side plane of the culling
//     cone). `bvh_cull` finds them with a bounding volume hierarchy over the
//     faces' boxes: a node is skipped only when its box misses the shaft's
//     box (the same comparisons as the face test, and a node's box contains
//     its faces' boxes) or lies wholly outside one of those half-spaces by a
//     margin (kCullMargin) over 10^4 times the worst rounding error of the
//     box bound and of the per-vertex test together, so every face of a
//     skipped node would have failed the same tests. The faces not skipped
//     go through the same code as without the hierarchy, and their
//     projections are sorted back into face order before the boolean: the
//     exact computation sees the same polygons in the same order. (The order
//     matters: CGAL's output boundaries, their vertices and where each
//     starts, and so the rounding of the contour sum, may depend on it.)
//   - `umbra_test`: when the exact convex hull of one projected piece
//     contains every vertex of E (exact orientations on the very doubles the
//     boolean would get), the boolean would find nothing of E left whatever
//     the other occluders are, and return exactly 0: it is returned at once,
//     before the other faces are even found.
//   - Before it, a corner of E in front of x strictly outside every hull
//     means light is seen around it: the union test could not succeed and is
//     skipped (no answer changes).
//   - `union_umbra_test`: otherwise, when E is convex, E (clipped to x's
//     front by the same polygon as in step 1) minus the union of the hulls is
//     computed as convex pieces with exact (lazy) vertices, cutting along the
//     hulls' edges; when nothing is left the answer is exactly 0 again. A
//     wall with a door notch is cut into triangles that hide a light only
//     together. Their clipped ends on a shared diagonal, or along x's
//     horizon, can differ by rounding; the boolean then finds a sliver of
//     light (1e-17 of a factor) between them, and so does this test: it only
//     answers 0 where the boolean would.
// Profile and figures: docs/PERFORMANCE.md, "Exact direct light at scale".
//
// Thread safety: the constructor precomputes plain doubles only (and the BVH);
// every CGAL object of the exact kernel (its lazy reference-counted numbers
// are not safe to share between threads) is created and destroyed inside one
// call. Each thread keeps its own scratch buffers (doubles and filtered-kernel
// points only) between calls.
#include "transport/exact_direct.h"

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_set_2.h>
#include <CGAL/Polygon_with_holes_2.h>
#include <CGAL/convex_hull_2.h>
#include <CGAL/Polygon_2_algorithms.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <numeric>

#include "geometry/lambert.h"
#include "geometry/polygon.h"
#include "util/check.h"

namespace penumbra::transport {
namespace {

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
constexpr int kBvhLeafSize = 4;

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
  Bounds3 bounds;
  double lo_x = 0, lo_y = 0, hi_x = 0, hi_y = 0;  // 2-D bounds in the emitter frame
  // The emitter in its frame, counter-clockwise, for the union umbra test
  // when it is convex (exact orientations; its consecutive repeated vertices
  // dropped, as for the boolean); empty otherwise, and the test is skipped.
  std::vector<Vec2> convex_polygon;
  // Faces with some vertex strictly in front of the emitter's plane: the only
  // ones that can come between it and a point that sees it. Precomputed for
  // emitting faces only (O(emitters x faces) bits); for a face that does not
  // emit, every face is a candidate and the per-query tests do the culling.
  bool has_candidates = false;
  std::vector<bool> is_candidate;
};

// A bounding volume hierarchy over the faces' boxes (median splits, as
// discontinuity::FaceBvh; that class only answers planar-region and
// half-space queries, and the shaft is a convex volume).
struct FaceTree {
  struct Node {
    Bounds3 bounds;
    int left = -1, right = -1;  // children, or -1 for a leaf
    int first = 0, count = 0;   // leaf: faces order[first, first + count)
  };
  std::vector<Node> nodes;
  std::vector<int> order;

  void build_tree(const std::vector<Bounds3>& face_bounds) {
    const int n = int(face_bounds.size());
    std::vector<Vec3> centres(static_cast<std::size_t>(n));
    for (int f = 0; f < n; ++f) {
      const Bounds3& b = face_bounds[std::size_t(f)];
      // A face without vertices (empty bounds) gets some finite centre: it
      // meets no query anyway, and the split's comparisons stay ordered.
      if (!b.empty()) centres[std::size_t(f)] = (b.lo + b.hi) * 0.5;
    }
    order.resize(std::size_t(n));
    std::iota(order.begin(), order.end(), 0);
    if (n == 0) return;
    nodes.reserve(std::size_t(2 * n));
    build(0, n, face_bounds, centres);
  }

  int build(int first, int count, const std::vector<Bounds3>& face_bounds,
            const std::vector<Vec3>& centres) {
    const int id = int(nodes.size());
    nodes.push_back({});
    Bounds3 b, cb;
    for (int i = first; i < first + count; ++i) {
      const int f = order[std::size_t(i)];
      b.extend(face_bounds[std::size_t(f)]);
      cb.extend(centres[std::size_t(f)]);
    }
    nodes[std::size_t(id)].bounds = b;
    if (count <= kBvhLeafSize) {
      nodes[std::size_t(id)].first = first;
      nodes[std::size_t(id)].count = count;
      return id;
    }
    const Vec3 d = cb.diagonal();
    const int axis = d.x >= d.y && d.x >= d.z ? 0 : (d.y >= d.z ? 1 : 2);
    const int half = count / 2;
    // Median split by centre, ties broken by face index: the tree depends on
    // the scene only (and its depth is at most log2(faces) + 1).
    auto begin = order.begin() + first;
    std::nth_element(begin, begin + half, begin + count, [&](int a, int c) {
      const double ka = centres[std::size_t(a)][axis], kc = centres[std::size_t(c)][axis];
      return ka < kc || (ka == kc && a < c);
    });
    const int left = build(first, half, face_bounds, centres);
    const int right = build(first + half, count - half, face_bounds, centres);
    nodes[std::size_t(id)].left = left;
    nodes[std::size_t(id)].right = right;
    return id;
  }

  // Calls visit(f) for the faces of every leaf whose box `keep(box)` accepts
  // (keep must accept every ancestor's box of a face it would accept), nearer
  // children of x first; stops and returns true as soon as visit does.
  template <typename Keep, typename Visit>
  bool search(const Vec3& x, Keep keep, Visit visit, std::uint64_t* nodes_visited) const {
    if (nodes.empty()) return false;
    // At most one entry per level and one more: the depth is below 40 for
    // any face count an int holds.
    int stack[160];
    int top = 0;
    stack[top++] = 0;
    std::uint64_t visited = 0;
    bool stopped = false;
    while (top > 0 && !stopped) {
      const Node& node = nodes[std::size_t(stack[--top])];
      ++visited;
      if (!keep(node.bounds)) continue;
      if (node.left < 0) {
        for (int i = node.first; i < node.first + node.count && !stopped; ++i)
          stopped = visit(order[std::size_t(i)]);
        continue;
      }
      const double dl = distance_squared(nodes[std::size_t(node.left)].bounds, x);
      const double dr = distance_squared(nodes[std::size_t(node.right)].bounds, x);
      // Pushed last, popped first: the nearer child.
      if (dl <= dr) {
        stack[top++] = node.right;
        stack[top++] = node.left;
      } else {
        stack[top++] = node.left;
        stack[top++] = node.right;
      }
    }
    if (nodes_visited) *nodes_visited += visited;
    return stopped;
  }

  static double distance_squared(const Bounds3& b, const Vec3& x) {
    double s = 0;
    for (int i = 0; i < 3; ++i) {
      const double d = std::max({b.lo[i] - x[i], 0.0, x[i] - b.hi[i]});
      s += d * d;
    }
    return s;
  }
};

// An affine function dot(p - x, m) + c whose positive side a face must reach
// (some vertex with value > 0) to pass a whole-face test; `margin` as in
// kCullMargin.
struct HalfSpace {
  Vec3 m;
  double c = 0, margin = 0;
};

HalfSpace half_space(const Vec3& m, double c, double r) {
  const double m1 = std::abs(m.x) + std::abs(m.y) + std::abs(m.z);
  return {m, c, kCullMargin * (4 * r * m1 + std::abs(c))};
}

// False only if no point of `b` is within the margin of the positive side.
bool box_reaches(const Bounds3& b, const Vec3& x, const HalfSpace& h) {
  const Vec3 centre = (b.lo + b.hi) * 0.5, e = (b.hi - b.lo) * 0.5;
  const double top = dot(centre - x, h.m) +
                     (std::abs(h.m.x) * e.x + std::abs(h.m.y) * e.y + std::abs(h.m.z) * e.z) + h.c;
  return !(top < -h.margin);
}

double max_abs_coordinate(const Vec3& p) {
  return std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)});
}

// A projected piece that survived culling: its exact convex hull, whose
// vertices are shadow_points[first, first + count), counter-clockwise.
struct Shadow {
  int face = 0, piece = 0;
  std::uint32_t first = 0, count = 0;
};

// The convex hull of `pts` with exact predicates (CGAL's default algorithm:
// the same vertices in the same order as the exact-constructions kernel would
// give on the same doubles, since only predicates decide it), appended to
// `out`; returns how many vertices (fewer than 3: no area, edge-on).
std::size_t filtered_hull(const std::vector<Vec2>& pts, std::vector<FilteredPoint2>& in,
                          std::vector<FilteredPoint2>& hull, std::vector<Vec2>& out) {
  in.clear();
  hull.clear();
  for (const Vec2& p : pts) in.emplace_back(p.x, p.y);
  CGAL::convex_hull_2(in.begin(), in.end(), std::back_inserter(hull));
  if (hull.size() < 3) return 0;
  for (const FilteredPoint2& p : hull) out.push_back({p.x(), p.y()});
  return hull.size();
}

// True if the closed convex polygon `hull` (counter-clockwise, at least three
// vertices, not all collinear) contains every point of `pts`: exact.
bool hull_contains_all(const Vec2* hull, std::size_t count, const std::vector<Vec2>& pts) {
  for (const Vec2& q : pts) {
    const FilteredPoint2 qp(q.x, q.y);
    for (std::size_t i = 0; i < count; ++i) {
      const Vec2& a = hull[i];
      const Vec2& b = hull[(i + 1) % count];
      if (CGAL::orientation(FilteredPoint2(a.x, a.y), FilteredPoint2(b.x, b.y), qp) ==
          CGAL::RIGHT_TURN)
        return false;
    }
  }
  return true;
}

double cross2(const Vec2& o, const Vec2& a, const Vec2& b) { return cross(a - o, b - o); }

// Andrew's monotone chain on doubles; only used for the (conservative) culling
// cone, so inexact predicates are harmless there.
std::vector<Vec2> convex_hull_double(std::vector<Vec2> p) {
  std::sort(p.begin(), p.end(),
            [](const Vec2& a, const Vec2& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return p;
  std::vector<Vec2> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross2(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross2(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

bool is_convex_ccw(const std::vector<Vec2>& p) {
  const std::size_t k = p.size();
  for (std::size_t i = 0; i < k; ++i)
    if (cross2(p[i], p[(i + 1) % k], p[(i + 2) % k]) < 0) return false;
  return true;
}

std::array<Vec3, 3> spanning_triangle(const std::vector<Vec3>& piece) {
  std::array<Vec3, 3> best{piece[0], piece[1], piece[2]};
  double best_area = -1;
  for (std::size_t i = 1; i + 1 < piece.size(); ++i)
    for (std::size_t j = i + 1; j < piece.size(); ++j) {
      double a = length_squared(cross(piece[i] - piece[0], piece[j] - piece[0]));
      if (a > best_area) {
        best_area = a;
        best = {piece[0], piece[i], piece[j]};
      }
    }
  return best;
}

FilteredPoint3 filtered(const Vec3& p) { return {p.x, p.y, p.z}; }

// A coordinate of an exact point as a double: the lazy kernel's interval
// midpoint when the interval is already as tight as rounding a coordinate of
// magnitude `scale` (the emitter's size) would be (about 99% of calls in the
// tests), the exact value rounded otherwise. (CGAL::to_double on a lazy
// number only promises a relative precision of 1e-5 by default.)
double to_double_tight(const Exact::FT& v, double scale) {
  const CGAL::Interval_nt<false>& i = v.approx();
  double lo = i.inf(), hi = i.sup();
  if (hi - lo <= 1e-15 * std::max({std::abs(lo), std::abs(hi), scale})) return 0.5 * (lo + hi);
  return CGAL::to_double(v.exact());
}

// The exact convex hull of points given in doubles, as a counter-clockwise
// polygon; empty when the points span no area (an occluder seen edge-on).
ExactPolygon2 exact_hull(const std::vector<Vec2>& pts) {
  std::vector<ExactPoint2> in;
  in.reserve(pts.size());
  for (const Vec2& p : pts) in.emplace_back(p.x, p.y);
  std::vector<ExactPoint2> hull;
  CGAL::convex_hull_2(in.begin(), in.end(), std::back_inserter(hull));
  if (hull.size() < 3) return {};
  return ExactPolygon2(hull.begin(), hull.end());
}

// Sutherland-Hodgman against the half-plane a + b*q.x + c*q.y >= 0 (convex in,
// convex out).
std::vector<Vec2> clip_half_plane(const std::vector<Vec2>& poly, double a, double b, double c) {
  std::vector<Vec2> out;
  const std::size_t k = poly.size();
  for (std::size_t i = 0; i < k; ++i) {
    const Vec2& p = poly[i];
    const Vec2& q = poly[(i + 1) % k];
    double fp = a + b * p.x + c * p.y, fq = a + b * q.x + c * q.y;
    if (fp >= 0) out.push_back(p);
    if ((fp >= 0) != (fq >= 0)) out.push_back(p + (q - p) * (fp / (fp - fq)));
  }
  return out;
}

// clip_polygon (geometry/polygon.h) in place, with the same arithmetic on the
// same doubles (so the same vertices), without a new vector per plane, and
// without copying when every vertex is kept (clip_polygon then returns the
// polygon itself).
void clip_in_place(std::vector<Vec3>& poly, std::vector<Vec3>& scratch, std::vector<double>& dist,
                   const Vec3& point, const Vec3& normal) {
  const std::size_t k = poly.size();
  dist.resize(k);
  bool all_in = true;
  for (std::size_t i = 0; i < k; ++i) {
    dist[i] = dot(poly[i] - point, normal);
    all_in = all_in && dist[i] >= 0;
  }
  if (all_in) return;
  scratch.clear();
  for (std::size_t i = 0; i < k; ++i) {
    const std::size_t j = (i + 1) % k;
    const Vec3& a = poly[i];
    const Vec3& b = poly[j];
    const double da = dist[i], db = dist[j];
    if (da >= 0) scratch.push_back(a);
    if ((da >= 0) != (db >= 0)) {
      double t = da / (da - db);
      scratch.push_back(a + (b - a) * t);
    }
  }
  poly.swap(scratch);
}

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
};

// x's tangent plane meets the emitter plane in the line
//   a + b q.x + c q.y = 0  (q in the emitter frame);
// the side in front of x, as a large convex polygon around the emitter (empty
// if none of that polygon is in front).
ExactPolygon2 front_polygon(const Vec3& x, const Vec3& n, const Frame& ef, const EmitterData& ed) {
  double a = dot(ef.origin - x, n), b = dot(ef.u, n), c = dot(ef.v, n);
  double pad = std::max(ed.hi_x - ed.lo_x, ed.hi_y - ed.lo_y);
  std::vector<Vec2> box{{ed.lo_x - pad, ed.lo_y - pad},
                        {ed.hi_x + pad, ed.lo_y - pad},
                        {ed.hi_x + pad, ed.hi_y + pad},
                        {ed.lo_x - pad, ed.hi_y + pad}};
  return exact_hull(clip_half_plane(box, a, b, c));
}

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
Box2 box_of(const Vec2* p, std::size_t count) {
  Box2 b{INFINITY, INFINITY, -INFINITY, -INFINITY};
  for (std::size_t k = 0; k < count; ++k) {
    b.lo_x = std::min(b.lo_x, p[k].x), b.hi_x = std::max(b.hi_x, p[k].x);
    b.lo_y = std::min(b.lo_y, p[k].y), b.hi_y = std::max(b.hi_y, p[k].y);
  }
  return b;
}

// Whether two boxes have no interior in common.
bool disjoint(const Box2& a, const Box2& b) {
  return a.hi_x <= b.lo_x || a.lo_x >= b.hi_x || a.hi_y <= b.lo_y || a.lo_y >= b.hi_y;
}

// Conservative bounds of a piece (the intervals of its lazy coordinates).
Box2 piece_box(const ConvexPiece& p) {
  Box2 b{INFINITY, INFINITY, -INFINITY, -INFINITY};
  for (const ExactPoint2& q : p) {
    const std::pair<double, double> ix = CGAL::to_interval(q.x()), iy = CGAL::to_interval(q.y());
    b.lo_x = std::min(b.lo_x, ix.first), b.hi_x = std::max(b.hi_x, ix.second);
    b.lo_y = std::min(b.lo_y, iy.first), b.hi_y = std::max(b.hi_y, iy.second);
  }
  return b;
}

// Where a convex piece lies against the line through a and b.
enum class Cut {
  kLeft,   // no vertex strictly right: all of it on the closed left
  kRight,  // no vertex strictly left
  kBoth,   // the line crosses its interior: both parts have positive area
};

// Cuts the convex piece `p` by the line (a, b); with kBoth, `left` and `right`
// get the two parts (convex, counter-clockwise, positive area).
Cut cut_piece(const ConvexPiece& p, const ExactPoint2& a, const ExactPoint2& b, ConvexPiece& left,
              ConvexPiece& right, std::vector<CGAL::Orientation>& side) {
  side.clear();
  bool has_left = false, has_right = false;
  for (const ExactPoint2& q : p) {
    side.push_back(CGAL::orientation(a, b, q));
    has_left |= side.back() == CGAL::LEFT_TURN;
    has_right |= side.back() == CGAL::RIGHT_TURN;
  }
  if (!has_right) return Cut::kLeft;
  if (!has_left) return Cut::kRight;
  left.clear();
  right.clear();
  const ExactLine2 line(a, b);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::size_t j = (i + 1) % p.size();
    if (side[i] != CGAL::RIGHT_TURN) left.push_back(p[i]);
    if (side[i] != CGAL::LEFT_TURN) right.push_back(p[i]);
    if ((side[i] == CGAL::LEFT_TURN && side[j] == CGAL::RIGHT_TURN) ||
        (side[i] == CGAL::RIGHT_TURN && side[j] == CGAL::LEFT_TURN)) {
      const auto hit = CGAL::intersection(ExactSegment2(p[i], p[j]), line);
      const ExactPoint2* point = hit ? boost::get<ExactPoint2>(&*hit) : nullptr;
      PENUMBRA_CHECK(point != nullptr);  // its ends are strictly on both sides
      left.push_back(*point);
      right.push_back(*point);
    }
  }
  return Cut::kBoth;
}

// Subtracts the closed convex polygon `hull` (counter-clockwise) from the
// convex piece `p`, appending what is left (convex pieces of positive area,
// whose union is p minus the interior of hull) to `out`.
void subtract_hull(const ConvexPiece& p, const std::vector<ExactPoint2>& hull,
                   std::vector<ConvexPiece>& out) {
  ConvexPiece rest = p, inside, outside;
  std::vector<CGAL::Orientation> side;
  for (std::size_t e = 0; e < hull.size(); ++e) {
    switch (cut_piece(rest, hull[e], hull[(e + 1) % hull.size()], inside, outside, side)) {
      case Cut::kLeft:  // all of it on the hull's side of this edge
        break;
      case Cut::kRight:  // none of it inside the hull: all of it stays
        out.push_back(std::move(rest));
        return;
      case Cut::kBoth:
        out.push_back(outside);
        rest.swap(inside);
        break;
    }
  }
  // What is left of `rest` lies in the hull: subtracted.
}

// The same subtraction in doubles (ExactDirect::irradiance_in_doubles): the
// convex piece `p` (counter-clockwise) minus the convex hull `hull`, as
// convex pieces appended to `out`; parts thinner than rounding are dropped
// with the sign test (a vertex within `eps` of a cutting line is on it).
void subtract_hull_doubles(const std::vector<Vec2>& p, const Vec2* hull, std::size_t count,
                           double eps, std::vector<std::vector<Vec2>>& out) {
  std::vector<Vec2> rest = p, inside, outside;
  std::vector<double> dist;
  for (std::size_t e = 0; e < count; ++e) {
    const Vec2 a = hull[e], d = hull[(e + 1) % count] - a;
    const double len = length(d);
    if (!(len > 0)) continue;
    dist.clear();
    bool has_left = false, has_right = false;
    for (const Vec2& q : rest) {
      dist.push_back(cross(d, q - a) / len);  // > 0: left, inside the hull's side
      has_left |= dist.back() > eps;
      has_right |= dist.back() < -eps;
    }
    if (!has_right) continue;
    if (!has_left) {
      out.push_back(std::move(rest));
      return;
    }
    inside.clear();
    outside.clear();
    for (std::size_t i = 0; i < rest.size(); ++i) {
      const std::size_t j = (i + 1) % rest.size();
      const double di = dist[i], dj = dist[j];
      if (di >= -eps) inside.push_back(rest[i]);
      if (di <= eps) outside.push_back(rest[i]);
      if ((di > eps && dj < -eps) || (di < -eps && dj > eps)) {
        const Vec2 q = rest[i] + (rest[j] - rest[i]) * (di / (di - dj));
        inside.push_back(q);
        outside.push_back(q);
      }
    }
    if (outside.size() >= 3) out.push_back(outside);
    rest.swap(inside);
    if (rest.size() < 3) return;
  }
}

// The polygon without consecutive repeated vertices, counter-clockwise, if it
// is convex with positive area (exact orientations of consecutive vertices,
// all of one sign or zero, not all zero: for a simple polygon, as validation
// guarantees, that is convexity); empty otherwise.
std::vector<Vec2> exactly_convex_ccw(const std::vector<Vec2>& poly) {
  std::vector<Vec2> p;
  for (const Vec2& q : poly)
    if (p.empty() || !(p.back().x == q.x && p.back().y == q.y)) p.push_back(q);
  while (p.size() > 1 && p.front().x == p.back().x && p.front().y == p.back().y) p.pop_back();
  if (p.size() < 3) return {};
  bool left = false, right = false;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec2& a = p[i];
    const Vec2& b = p[(i + 1) % p.size()];
    const Vec2& c = p[(i + 2) % p.size()];
    const CGAL::Orientation o = CGAL::orientation(
        FilteredPoint2(a.x, a.y), FilteredPoint2(b.x, b.y), FilteredPoint2(c.x, c.y));
    left |= o == CGAL::LEFT_TURN;
    right |= o == CGAL::RIGHT_TURN;
  }
  if (left == right) return {};  // both turns (not convex) or none (no area)
  if (right) std::reverse(p.begin(), p.end());
  return p;
}

// True if the emitter (convex pieces `emitter`) minus the union of `hulls`
// has no area. False if it has, or if the pieces grow past kMaxUnionPieces.
bool union_covers(std::vector<ConvexPiece> left, const std::vector<std::vector<ExactPoint2>>& hulls,
                  const std::vector<Box2>& hull_boxes) {
  std::vector<ConvexPiece> next;
  for (std::size_t h = 0; h < hulls.size() && !left.empty(); ++h) {
    next.clear();
    for (ConvexPiece& p : left) {
      if (disjoint(piece_box(p), hull_boxes[h])) {
        next.push_back(std::move(p));  // no interior in common
        continue;
      }
      subtract_hull(p, hulls[h], next);
    }
    left.swap(next);
    if (left.size() > kMaxUnionPieces) return false;
  }
  return left.empty();
}

}  // namespace

struct ExactDirect::Impl {
  std::vector<FaceData> faces;
  std::vector<EmitterData> emitters;
  FaceTree tree;
  double scene_extent = 0;  // the largest absolute coordinate of any vertex
};

ExactDirect::ExactDirect(const scene::Scene& scene_, const ExactDirectOptions& options_)
    : scene(scene_), options(options_), impl(new Impl) {
  const int m = int(scene.faces.size());
  impl->faces.resize(m);
  std::vector<Bounds3> face_bounds(static_cast<std::size_t>(m));
  for (int f = 0; f < m; ++f) {
    const scene::Face& face = scene.faces[f];
    FaceData& d = impl->faces[f];
    d.bounds = polygon_bounds(face.vertices);
    face_bounds[std::size_t(f)] = d.bounds;
    for (const Vec3& p : face.vertices)
      impl->scene_extent = std::max(impl->scene_extent, max_abs_coordinate(p));
    if (face.vertices.size() < 3) continue;
    if (is_convex_ccw(face.local) || face.triangles.empty()) {
      d.pieces.push_back(face.vertices);
    } else {
      for (const auto& t : face.triangles)
        d.pieces.push_back({face.vertices[t[0]], face.vertices[t[1]], face.vertices[t[2]]});
    }
    for (const auto& piece : d.pieces) d.piece_planes.push_back(spanning_triangle(piece));
  }
  for (int f = 0; f < m; ++f) {
    if (!scene.material_of(f).emits() || scene.faces[f].vertices.size() < 3) continue;
    emitters.push_back(f);
  }
  // Every face gets the cheap part of the emitter data, so visible_form_factor
  // accepts any face as `emitter`, emitting or not.
  impl->emitters.resize(m);
  for (int e = 0; e < m; ++e) {
    const scene::Face& face = scene.faces[e];
    EmitterData& d = impl->emitters[e];
    d.face = e;
    if (face.vertices.size() < 3) continue;
    d.bounds = polygon_bounds(face.vertices);
    std::vector<Vec2> hull = convex_hull_double(face.local);
    Vec2 lo = face.local[0], hi = face.local[0];
    for (const Vec2& q : face.local) {
      lo = {std::min(lo.x, q.x), std::min(lo.y, q.y)};
      hi = {std::max(hi.x, q.x), std::max(hi.y, q.y)};
    }
    d.lo_x = lo.x, d.lo_y = lo.y, d.hi_x = hi.x, d.hi_y = hi.y;
    d.convex_polygon = exactly_convex_ccw(face.local);
    Vec2 centre{0, 0};
    for (const Vec2& q : hull) centre = centre + q * (1.0 / double(hull.size()));
    // Push every hull vertex away from the vertex mean: the mean is inside the
    // convex hull, so each hull edge moves outward.
    double size = std::max(hi.x - lo.x, hi.y - lo.y);
    for (const Vec2& q : hull) {
      Vec2 dq = q - centre;
      double len = length(dq);
      Vec2 pushed = len > 0 ? q + dq * (kConeMargin * size / len) : q;
      d.cone_base.push_back(face.frame.to_world(pushed));
    }
    if (!scene.material_of(e).emits()) continue;
    d.has_candidates = true;
    d.is_candidate.assign(std::size_t(m), false);
    for (int f = 0; f < m; ++f) {
      if (f == e) continue;
      bool in_front = false;
      for (const Vec3& p : scene.faces[f].vertices)
        if (face.frame.height(p) > 0) in_front = true;
      if (in_front) d.is_candidate[std::size_t(f)] = true;
    }
  }
  impl->tree.build_tree(face_bounds);
}

ExactDirect::~ExactDirect() { delete impl; }

double ExactDirect::visible_form_factor(const Vec3& x, const Vec3& n, int receiver, int emitter,
                                        ExactDirectCounters* counters) const {
  return factor(x, n, receiver, emitter, counters, false);
}

double ExactDirect::factor(const Vec3& x, const Vec3& n, int receiver, int emitter,
                           ExactDirectCounters* counters, bool in_doubles) const {
  PENUMBRA_CHECK(emitter >= 0 && emitter < int(scene.faces.size()));
  if (emitter == receiver) return 0;  // a planar face does not see itself
  const scene::Face& e_face = scene.faces[emitter];
  const EmitterData& ed = impl->emitters[emitter];
  if (e_face.vertices.size() < 3) return 0;
  const Frame& ef = e_face.frame;

  // One-sided emitter: x must be strictly in front of it.
  const double hx = ef.height(x);
  if (!(hx > 0)) return 0;

  // Which emitter vertices lie in front of x's tangent plane.
  bool any_front = false, any_behind = false;
  for (const Vec3& p : e_face.vertices) {
    double s = dot(p - x, n);
    if (s > 0) any_front = true;
    if (s < 0) any_behind = true;
  }
  if (!any_front) return 0;

  // Side planes of the culling cone (apex x, base: the pushed-out hull of the
  // emitter), oriented inward.
  const std::size_t nb = ed.cone_base.size();
  thread_local Scratch scratch;
  std::vector<Vec3>& side = scratch.side;
  side.resize(nb);
  {
    Vec3 centre;
    for (const Vec3& p : ed.cone_base) centre += p / double(nb);
    for (std::size_t i = 0; i < nb; ++i) {
      Vec3 m = cross(ed.cone_base[i] - x, ed.cone_base[(i + 1) % nb] - x);
      side[i] = dot(centre - x, m) < 0 ? -m : m;
    }
  }
  Bounds3 pyramid = ed.bounds;
  pyramid.extend(x);

  const Vec2 xl = ef.to_local(x);
  const Vec3 origin_rel = ef.origin - x;  // emitter plane, relative to x
  // Projections, in the emitter frame, of the pieces that survive culling.
  std::vector<Shadow>& shadows = scratch.shadows;
  std::vector<Vec2>& shadow_points = scratch.shadow_points;
  std::vector<Vec3>& rel = scratch.rel;
  std::vector<Vec2>& projected = scratch.projected;
  std::vector<FilteredPoint2>& hull_in = scratch.hull_in;
  std::vector<FilteredPoint2>& hull_out = scratch.hull_out;
  std::vector<WholeShadow>& wholes = scratch.wholes;
  shadows.clear();
  shadow_points.clear();
  wholes.clear();
  if (counters) ++counters->pairs;

  // Everything one face contributes: its pieces' projections, appended to
  // `shadows` in piece order. True if one of them covers the whole emitter
  // (and options.umbra_test): the answer is then exactly 0.
  auto project_face = [&](int f) {
    if (counters) ++counters->faces_tested;
    if (ed.has_candidates && !ed.is_candidate[std::size_t(f)]) return false;
    if (f == receiver || f == emitter) return false;
    const FaceData& fd = impl->faces[f];
    if (!fd.bounds.overlaps(pyramid)) return false;
    const std::vector<Vec3>& verts = scene.faces[f].vertices;
    // Whole-face rejections: entirely on or behind the emitter's plane,
    // entirely at or beyond x's level (seen from the emitter), entirely on or
    // behind x's tangent plane, entirely outside one side of the cone.
    bool above_plane = false, below_x = false, front_x = false;
    for (const Vec3& p : verts) {
      Vec3 d = p - x;
      if (dot(d, ef.n) + hx > 0) above_plane = true;
      if (dot(d, ef.n) < 0) below_x = true;
      if (dot(d, n) > 0) front_x = true;
    }
    if (!above_plane || !below_x || !front_x) return false;
    bool outside = false;
    for (std::size_t i = 0; i < nb && !outside; ++i) {
      outside = true;
      for (const Vec3& p : verts)
        if (dot(p - x, side[i]) > 0) {
          outside = false;
          break;
        }
    }
    if (outside) return false;
    if (counters) ++counters->faces_in_shaft;

    // A concave face wholly strictly between x's level and the emitter's
    // plane, and in front of x, projects to one simple polygon: the boolean
    // gets that instead of the union of its triangles' hulls (a comb's 81
    // triangles share diagonals that rounding pulls a few ulps apart, and
    // the sweep pays for every sliver between them), if the projected
    // doubles still make a simple polygon (exact predicates). Its pieces are
    // still projected below for the umbra tests, which need convex hulls
    // (the union of the hulls covers what the polygon covers, up to those
    // slivers, so they answer 0 only where the polygon's boolean would).
    const std::size_t whole_first = shadow_points.size();
    bool whole = false;
    if (fd.pieces.size() > 1) {
      bool inside = true;
      for (const Vec3& p : verts) {
        const Vec3 d = p - x;
        inside = inside && dot(d, ef.n) + hx > 0 && dot(d, ef.n) < 0 && dot(d, n) > 0;
      }
      if (inside) {
        std::vector<FilteredPoint2>& check = scratch.simple_check;
        check.clear();
        for (const Vec3& p : verts) {
          const Vec3 d = p - x;
          const double s = hx / -dot(d, ef.n);
          check.emplace_back(xl.x + dot(d, ef.u) * s, xl.y + dot(d, ef.v) * s);
        }
        if (CGAL::is_simple_2(check.begin(), check.end(), Filtered())) {
          const bool ccw = CGAL::orientation_2(check.begin(), check.end(), Filtered()) ==
                           CGAL::COUNTERCLOCKWISE;
          for (std::size_t i = 0; i < check.size(); ++i) {
            const FilteredPoint2& q = check[ccw ? i : check.size() - 1 - i];
            shadow_points.push_back({q.x(), q.y()});
          }
          whole = true;
        }
      }
    }
    const std::size_t pieces_before = shadows.size();
    const std::uint32_t whole_count = std::uint32_t(shadow_points.size() - whole_first);

    for (std::size_t k = 0; k < fd.pieces.size(); ++k) {
      const auto& tri = fd.piece_planes[k];
      // A piece whose plane contains x is seen edge-on: its projection is a
      // segment of zero area, whatever rounding would make of it.
      if (CGAL::orientation(filtered(tri[0]), filtered(tri[1]), filtered(tri[2]), filtered(x)) ==
          CGAL::COPLANAR)
        continue;
      // Work relative to x: differences of doubles near x are then accurate
      // relative to their own size, which matters for pieces close to x.
      rel.clear();
      for (const Vec3& p : fd.pieces[k]) rel.push_back(p - x);
      // on the emitter's side of its plane, in x's front half-space, in the cone
      clip_in_place(rel, scratch.clipped, scratch.dist, origin_rel, ef.n);
      if (rel.size() >= 3) clip_in_place(rel, scratch.clipped, scratch.dist, Vec3{}, n);
      for (std::size_t i = 0; i < nb && rel.size() >= 3; ++i)
        clip_in_place(rel, scratch.clipped, scratch.dist, Vec3{}, side[i]);
      if (rel.size() < 3) continue;
      // Central projection from x onto the emitter plane: d -> d * hx / depth,
      // with depth = hx - height(p) = -dot(d, n_e) in (0, hx]. Inside the cone
      // only x itself has depth 0; a vertex that rounding puts there means
      // the piece's plane passes through x (edge-on, zero area): skip it.
      projected.clear();
      bool through_apex = false;
      for (const Vec3& d : rel) {
        double depth = -dot(d, ef.n);
        if (!(depth > 0)) {
          through_apex = true;
          break;
        }
        double s = hx / depth;
        projected.push_back({xl.x + dot(d, ef.u) * s, xl.y + dot(d, ef.v) * s});
      }
      if (through_apex) continue;
      const Box2 pb = box_of(projected.data(), projected.size());
      if (disjoint(pb, Box2{ed.lo_x, ed.lo_y, ed.hi_x, ed.hi_y})) continue;
      const std::size_t first = shadow_points.size();
      const std::size_t count = filtered_hull(projected, hull_in, hull_out, shadow_points);
      if (count == 0) continue;
      shadows.push_back({f, int(k), std::uint32_t(first), std::uint32_t(count)});
      if (counters) ++counters->shadows;
      // Umbra: the hull contains the emitter (its bounds first: the hull lies
      // within the bounds of `projected`, and the emitter's are its vertices').
      if (options.umbra_test && pb.lo_x <= ed.lo_x && pb.hi_x >= ed.hi_x && pb.lo_y <= ed.lo_y &&
          pb.hi_y >= ed.hi_y && hull_contains_all(&shadow_points[first], count, e_face.local))
        return true;
    }
    // The whole polygon, kept if some piece reaches the emitter's bounds.
    if (whole && shadows.size() > pieces_before)
      wholes.push_back({f, std::uint32_t(whole_first), whole_count});
    return false;
  };

  bool umbra = false;
  if (options.bvh_cull) {
    // The node tests: the whole-face tests above, for a box (box_reaches).
    std::array<HalfSpace, 3> planes;
    const double r = std::max(impl->scene_extent, max_abs_coordinate(x));
    planes[0] = half_space(ef.n, hx, r);  // reaches in front of the emitter's plane
    planes[1] = half_space(-ef.n, 0, r);  // below x's level
    planes[2] = half_space(n, 0, r);      // in front of x
    std::vector<HalfSpace>& cone = scratch.cone;
    cone.resize(nb);
    for (std::size_t i = 0; i < nb; ++i) cone[i] = half_space(side[i], 0, r);
    auto keep = [&](const Bounds3& b) {
      if (!b.overlaps(pyramid)) return false;
      for (const HalfSpace& h : planes)
        if (!box_reaches(b, x, h)) return false;
      for (const HalfSpace& h : cone)
        if (!box_reaches(b, x, h)) return false;
      return true;
    };
    umbra = impl->tree.search(x, keep, project_face, counters ? &counters->nodes_visited : nullptr);
    // Back into face order (each face is in one leaf, its pieces in order).
    std::sort(shadows.begin(), shadows.end(), [](const Shadow& a, const Shadow& b) {
      return a.face < b.face || (a.face == b.face && a.piece < b.piece);
    });
  } else {
    const int face_count = int(scene.faces.size());
    for (int f = 0; f < face_count && !umbra; ++f) umbra = project_face(f);
  }
  if (umbra) {
    // The boolean would find nothing of the emitter left (every point of it
    // is in this hull, so in the union): exactly 0, as it would return.
    if (counters) ++counters->umbrae;
    return 0;
  }

  // Nothing in the way: Lambert's formula on the emitter itself (it does its
  // own horizon clipping), so the unoccluded case is exactly the plain factor.
  if (shadows.empty()) return point_polygon_form_factor(x, n, e_face.vertices);

  if (in_doubles) {
    // The emitter (its part in front of x) as convex pieces, minus every
    // hull in turn, in doubles; Lambert's formula over what is left. Too
    // many pieces (slivers between pieces of one face that rounding pulled
    // apart, multiplied): the exact path below decides.
    // The emitter's convex pieces: itself, or a concave one's triangles,
    // each clipped to x's front.
    std::vector<std::vector<Vec3>> parts;
    if (!ed.convex_polygon.empty()) {
      parts.push_back(e_face.vertices);
    } else {
      for (const auto& t : e_face.triangles)
        parts.push_back({e_face.vertices[std::size_t(t[0])], e_face.vertices[std::size_t(t[1])],
                         e_face.vertices[std::size_t(t[2])]});
    }
    std::vector<std::vector<Vec2>> left, next;
    for (std::vector<Vec3>& part : parts) {
      if (any_behind) part = clip_polygon(part, x, n);
      std::vector<Vec2> p;
      for (const Vec3& q : part) p.push_back(ef.to_local(q));
      if (signed_area(p) < 0) std::reverse(p.begin(), p.end());
      if (p.size() >= 3 && signed_area(p) > 0) left.push_back(std::move(p));
    }
    const double scale = std::max(ed.hi_x - ed.lo_x, ed.hi_y - ed.lo_y);
    const double eps = 1e-13 * scale;
    bool gave_up = false;
    for (const Shadow& sh : shadows) {
      const Vec2* hull = &shadow_points[sh.first];
      const Box2 hull_box = box_of(hull, sh.count);
      next.clear();
      for (std::vector<Vec2>& p : left) {
        if (disjoint(box_of(p.data(), p.size()), hull_box)) {
          next.push_back(std::move(p));
          continue;
        }
        subtract_hull_doubles(p, hull, sh.count, eps, next);
      }
      left.swap(next);
      if (left.size() > kMaxDoublePieces) {
        gave_up = true;
        break;
      }
      if (left.empty()) break;
    }
    if (!gave_up) {
      double f = 0;
      std::vector<Vec3> contour;
      for (const std::vector<Vec2>& p : left) {
        contour.clear();
        for (const Vec2& q : p) contour.push_back(ef.to_world(q));
        f += lambert_contour_sum(x, n, contour);
      }
      return std::max(0.0, f);
    }
  }

  // A corner of the emitter in front of x that lies strictly outside every
  // hull (exact predicates on the same doubles) has visible light around it:
  // the union cannot cover the emitter, so the union test would fail; it is
  // skipped, and the boolean decides (the same answer, much sooner: in a
  // penumbra the test's piece cutting was half the cost of a comb's shadow).
  bool corner_lit = false;
  if (!any_behind)
    for (const Vec2& q : ed.convex_polygon) {
      const std::vector<Vec2> corner{q};
      corner_lit = std::none_of(shadows.begin(), shadows.end(), [&](const Shadow& sh) {
        return hull_contains_all(&shadow_points[sh.first], sh.count, corner);
      });
      if (corner_lit) break;
    }
  if (options.union_umbra_test && !ed.convex_polygon.empty() && !corner_lit) {
    // (With one hull too: it may cover the part of E in front of x, not E.)
    // Larger hulls first: they leave fewer pieces for the rest.
    std::vector<std::size_t> by_area(shadows.size());
    std::vector<double> area(shadows.size(), 0.0);
    for (std::size_t i = 0; i < shadows.size(); ++i) {
      const Vec2* h = &shadow_points[shadows[i].first];
      for (std::uint32_t k = 0; k < shadows[i].count; ++k)
        area[i] += cross(h[k], h[(k + 1) % shadows[i].count]);  // twice the area (ccw)
      by_area[i] = i;
    }
    std::sort(by_area.begin(), by_area.end(), [&](std::size_t a, std::size_t b) {
      return area[a] > area[b] || (area[a] == area[b] && a < b);
    });
    std::vector<std::vector<ExactPoint2>> hulls;
    std::vector<Box2> boxes;
    for (std::size_t i : by_area) {
      const Shadow& sh = shadows[i];
      std::vector<ExactPoint2> hull;
      for (std::uint32_t k = sh.first; k < sh.first + sh.count; ++k)
        hull.emplace_back(shadow_points[k].x, shadow_points[k].y);
      hulls.push_back(std::move(hull));
      boxes.push_back(box_of(&shadow_points[sh.first], sh.count));
    }
    ConvexPiece whole;
    for (const Vec2& q : ed.convex_polygon) whole.emplace_back(q.x, q.y);
    // The boolean subtracts from the emitter's part in front of x (below);
    // the same polygon, from the same doubles, clips `whole` here.
    bool nothing_in_front = false;
    if (any_behind) {
      const ExactPolygon2 front = front_polygon(x, n, ef, ed);
      nothing_in_front = front.is_empty();
      ConvexPiece left, right;
      std::vector<CGAL::Orientation> turns;
      for (auto e = front.edges_begin(); e != front.edges_end() && !nothing_in_front; ++e) {
        const Cut cut = cut_piece(whole, e->source(), e->target(), left, right, turns);
        if (cut == Cut::kRight) nothing_in_front = true;
        if (cut == Cut::kBoth) whole.swap(left);
      }
    }
    if (nothing_in_front || union_covers({std::move(whole)}, hulls, boxes)) {
      // The boolean's visible part (the emitter in front of x) lies in the
      // union, or has no area: it would find nothing left, and return
      // exactly 0.
      if (counters) ++counters->union_umbrae;
      return 0;
    }
  }
  if (counters) ++counters->booleans;

  std::vector<ExactPoint2> e_pts;
  e_pts.reserve(e_face.local.size());
  for (const Vec2& q : e_face.local) {
    ExactPoint2 p(q.x, q.y);
    if (e_pts.empty() || e_pts.back() != p) e_pts.push_back(p);
  }
  while (e_pts.size() > 1 && e_pts.front() == e_pts.back()) e_pts.pop_back();
  if (e_pts.size() < 3) return 0;
  ExactPolygon2 e_poly(e_pts.begin(), e_pts.end());
  if (e_poly.orientation() == CGAL::CLOCKWISE) e_poly.reverse_orientation();
  ExactPolygonSet2 visible(e_poly);

  if (any_behind) {
    ExactPolygon2 front = front_polygon(x, n, ef, ed);
    if (front.is_empty()) return 0;
    visible.intersection(front);
  }

  std::vector<ExactPolygon2> shadow_polygons;
  shadow_polygons.reserve(shadows.size());
  std::vector<ExactPoint2> hull;
  std::sort(wholes.begin(), wholes.end(),
            [](const WholeShadow& a, const WholeShadow& b) { return a.face < b.face; });
  auto polygon_of = [&](std::uint32_t first, std::uint32_t count) {
    hull.clear();
    for (std::uint32_t i = first; i < first + count; ++i)
      hull.emplace_back(shadow_points[i].x, shadow_points[i].y);
    shadow_polygons.emplace_back(hull.begin(), hull.end());
  };
  // In face order; a face with a whole polygon gives it once, for its pieces.
  std::size_t w = 0;
  for (std::size_t i = 0; i < shadows.size(); ++i) {
    const Shadow& sh = shadows[i];
    while (w < wholes.size() && wholes[w].face < sh.face) ++w;
    if (w < wholes.size() && wholes[w].face == sh.face) {
      if (i == 0 || shadows[i - 1].face != sh.face) polygon_of(wholes[w].first, wholes[w].count);
      continue;
    }
    polygon_of(sh.first, sh.count);
  }
  ExactPolygonSet2 shadow;
  shadow.join(shadow_polygons.begin(), shadow_polygons.end());
  visible.difference(shadow);

  std::vector<ExactPolygonWithHoles2> parts;
  visible.polygons_with_holes(std::back_inserter(parts));
  std::vector<Vec3> contour;
  const double scale = std::max(ed.hi_x - ed.lo_x, ed.hi_y - ed.lo_y);
  auto contour_sum = [&](const ExactPolygon2& p) {
    contour.clear();
    for (auto v = p.vertices_begin(); v != p.vertices_end(); ++v)
      contour.push_back(
          ef.to_world({to_double_tight(v->x(), scale), to_double_tight(v->y(), scale)}));
    return lambert_contour_sum(x, n, contour);
  };
  double factor = 0;
  for (const ExactPolygonWithHoles2& part : parts) {
    // CGAL gives outer boundaries counter-clockwise and holes clockwise: the
    // contour sum of a clockwise hole is minus the hole's factor.
    factor += contour_sum(part.outer_boundary());
    for (auto h = part.holes_begin(); h != part.holes_end(); ++h) factor += contour_sum(*h);
  }
  return std::max(0.0, factor);
}

Rgb ExactDirect::irradiance(const Vec3& x, const Vec3& n, int receiver,
                            ExactDirectCounters* counters) const {
  return irradiance_impl(x, n, receiver, counters, false);
}

Rgb ExactDirect::irradiance_in_doubles(const Vec3& x, const Vec3& n, int receiver) const {
  return irradiance_impl(x, n, receiver, nullptr, true);
}

Rgb ExactDirect::irradiance_impl(const Vec3& x, const Vec3& n, int receiver,
                                 ExactDirectCounters* counters, bool in_doubles) const {
  Rgb h;
  for (int e : emitters) {
    if (e == receiver) continue;
    double f = factor(x, n, receiver, e, counters, in_doubles);
    if (f > 0) h += scene.material_of(e).exitance * f;
  }
  const FilteredPoint3 xp = filtered(x);
  for (const scene::PointLight& light : scene.point_lights) {
    Vec3 d = light.position - x;
    double r2 = length_squared(d);
    double cos_theta = dot(n, d) / std::sqrt(r2);
    if (!(r2 > 0) || !(cos_theta > 0)) continue;
    // Visibility: the open segment (x, light) must cross no face. Exact
    // orientation predicates on the faces' triangles. A segment that only
    // touches a face's plane at an end point (x on a wall, a light mounted
    // flush on the ceiling) or lies in the plane (grazing) is not blocked: only
    // a crossing with x and the light strictly on opposite sides of a triangle's
    // plane, through the closed triangle, blocks.
    const FilteredPoint3 lp = filtered(light.position);
    Bounds3 seg;
    seg.extend(x);
    seg.extend(light.position);
    // Whether some face blocks does not depend on the order the faces are
    // tried in: the hierarchy (boxes that meet the segment's box) gives the
    // same answer as the loop over all faces.
    auto blocks = [&](int f) {
      if (f == receiver) return false;
      const scene::Face& face = scene.faces[f];
      if (!impl->faces[f].bounds.overlaps(seg)) return false;
      for (const auto& t : face.triangles) {
        FilteredPoint3 a = filtered(face.vertices[t[0]]), b = filtered(face.vertices[t[1]]),
                       c = filtered(face.vertices[t[2]]);
        CGAL::Orientation ox = CGAL::orientation(a, b, c, xp);
        CGAL::Orientation ol = CGAL::orientation(a, b, c, lp);
        if (ox == CGAL::COPLANAR || ol == CGAL::COPLANAR || ox == ol) continue;
        // The line through x and the light passes through the closed triangle
        // iff the three edge orientations agree (or vanish).
        CGAL::Orientation o1 = CGAL::orientation(xp, lp, a, b);
        CGAL::Orientation o2 = CGAL::orientation(xp, lp, b, c);
        CGAL::Orientation o3 = CGAL::orientation(xp, lp, c, a);
        bool has_pos = o1 == CGAL::POSITIVE || o2 == CGAL::POSITIVE || o3 == CGAL::POSITIVE;
        bool has_neg = o1 == CGAL::NEGATIVE || o2 == CGAL::NEGATIVE || o3 == CGAL::NEGATIVE;
        if (!(has_pos && has_neg)) return true;
      }
      return false;
    };
    bool blocked = false;
    if (options.bvh_cull) {
      blocked = impl->tree.search(
          x, [&](const Bounds3& box) { return box.overlaps(seg); }, blocks, nullptr);
    } else {
      for (int f = 0; f < int(scene.faces.size()) && !blocked; ++f) blocked = blocks(f);
    }
    if (!blocked) h += light.intensity * (cos_theta / r2);
  }
  return h;
}

}  // namespace penumbra::transport
