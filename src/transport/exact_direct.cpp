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
//   - `hider_cache`: each thread keeps, per emitter, the face whose piece
//     last ended a search in an umbra, and gives it to the umbra test before
//     searching. If it answers 0, so would the search: the face passes every
//     whole-face test (so every box that holds it passes the node tests,
//     which are those tests with a margin), the search reaches it unless an
//     earlier umbra ends it, and the same test on the same doubles answers
//     the same. Otherwise its projections are dropped and the search runs
//     as before.
//   - The cached face in closed form: before the cone is even set up, the
//     cached face's pieces are tested by piece_hides_region
//     (exact_direct_search.cpp) with x as the region: the piece's plane
//     between x and E's pushed-out hull (the culling cone's base), and the
//     rays from x to the base's corners crossing the piece inside its
//     edges, with margins far beyond rounding. Then the cache's own test
//     would clip the piece to the cone, project it onto the base, and find
//     the emitter inside: the same 0. A batch of points (below) asks it
//     once for all of them, with their hull as the region.
//   - The receiver's hidden emitters (`receiver_cull`): after an umbra at a
//     face, its pieces are given the same test with the receiver face (its
//     bounds in its frame, pushed out by kRegionSlack of the scene's extent) as the
//     region; a piece that hides E from all of it answers 0 for every later
//     point of that face within half that push, with no cone, cache or
//     search. Each thread keeps this record for the face whose points it is
//     asked (the mesher and the solve ask a face's points one after
//     another), and tries a few hiders per emitter before giving up. In a
//     building the lights of the other rooms are most of a point's
//     emitters, and one wall hides each from all of a face, or from all of
//     a batch.
//   - `wall_cull` (the lit mesher's light only; not the same bits): a
//     concave face kept from the last subtraction in doubles that left
//     nothing of E is tested as one polygon (polygon_hides_region) for x,
//     a batch and the receiver face; and while E's last pair was covered
//     so, the search subtracts each face's hulls in doubles as it meets
//     them and stops when nothing is left. The first answers 0 where the
//     exact light is 0, the second where the subtraction in doubles in the
//     search's order leaves nothing; in face order it would answer 0 or a
//     sliver of rounding along shared diagonals.
//   - `union_umbra_test`: otherwise, when E is convex, E (clipped to x's
//     front by the same polygon as in step 1) minus the union of the hulls is
//     computed as convex pieces with exact (lazy) vertices, cutting along the
//     hulls' edges; when nothing is left the answer is exactly 0 again. A
//     wall with a door notch is cut into triangles that hide a light only
//     together. Their clipped ends on a shared diagonal, or along x's
//     horizon, can differ by rounding; the boolean then finds a sliver of
//     light (1e-17 of a factor) between them, and so does this test: it only
//     answers 0 where the boolean would.
//   - A batch of points (irradiance_in_doubles of several, the lit mesher's
//     five across a strip) walks the BVH once per emitter for all of them,
//     keeping every node some point's search would keep; each point then
//     runs its own face tests on the faces found (walk_for_all).
// Profile and figures: docs/PERFORMANCE.md, "Exact direct light at scale".
//
// Thread safety: the constructor precomputes plain doubles only (and the BVH);
// every CGAL object of the exact kernel (its lazy reference-counted numbers
// are not safe to share between threads) is created and destroyed inside one
// call. Each thread keeps its own scratch buffers (doubles and filtered-kernel
// points only) between calls.
//
// The files: this one answers the queries (ExactDirect::factor: the
// projections, the umbra tests, the subtraction in doubles and the boolean's
// call); exact_direct_data.cpp precomputes the per-face and per-emitter
// data; exact_direct_search.cpp walks the BVH for the occluders;
// exact_direct_hulls.cpp, exact_direct_union.cpp and
// exact_direct_boolean.cpp hold the polygon operations;
// exact_direct_point_lights.cpp the point lights; exact_direct_internal.h
// what they share.
#include "transport/exact_direct.h"

#include <CGAL/Polygon_2_algorithms.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "discontinuity/face_bvh.h"
#include "geometry/lambert.h"
#include "geometry/polygon.h"
#include "transport/exact_direct_internal.h"
#include "util/check.h"

namespace penumbra::transport {
using namespace backprojection;

namespace {

// Per thread: for the instance `owner`, the face whose piece last covered
// each emitter (-1: none yet). Any face index answers correctly (the test
// is exact); a good one saves the search.
struct HiderCache {
  std::uint64_t owner = 0;
  std::vector<int> hider;
  // Per emitter, the concave face that last hid it with its pieces
  // together (wall_cull; -1: none yet).
  std::vector<int> wall;
  // Per emitter, whether its last pair's subtraction in doubles left
  // nothing of it (wall_cull: the next search subtracts as it goes).
  std::vector<char> covered;
};

// This thread's cache for the instance `id`: a few instances in use on one
// thread at once (the tests' paths side by side) keep theirs; a fifth
// takes the place of the one used least recently.
HiderCache& hider_cache(std::uint64_t id, std::size_t faces) {
  thread_local std::array<HiderCache, 4> caches;
  thread_local std::array<std::uint64_t, 4> used{};
  thread_local std::uint64_t clock = 0;
  std::size_t slot = 0;
  for (std::size_t k = 0; k < caches.size(); ++k) {
    if (caches[k].owner == id) {
      used[k] = ++clock;
      return caches[k];
    }
    if (used[k] < used[slot]) slot = k;
  }
  caches[slot].owner = id;
  caches[slot].hider.assign(faces, -1);
  caches[slot].wall.assign(faces, -1);
  caches[slot].covered.assign(faces, 0);
  used[slot] = ++clock;
  return caches[slot];
}

// Per thread: for the instance `owner`, the receiver face (and normal)
// whose points are being asked, and per emitter whether one convex piece
// hides it from the whole face (ExactDirectOptions::receiver_cull). The
// face's region is the box of its polygon in its frame, pushed out by
// `slack` in the frame and along the normal: its eight corners are what
// piece_hides_region tests, and a point is answered from it only if it
// lies within half of that push (so the rounding of to_local and height
// cannot take a point out of the box whose corners were tested).
struct ReceiverCull {
  static constexpr std::int8_t kHidden = -1;
  // Pieces tried per (receiver, emitter) before giving up on it: the faces
  // that hid the emitter from the face's first points.
  static constexpr std::int8_t kMaxTries = 3;
  std::uint64_t owner = 0;
  int receiver = -1;
  Vec3 n;
  std::uint32_t generation = 0;
  std::vector<std::uint32_t> stamp;  // per face: its state is valid when equal to generation
  std::vector<std::int8_t> state;    // per face as an emitter: kHidden, or pieces tried
  std::vector<std::int8_t> wall;     // the same for concave faces as a whole (wall_cull)
  std::array<Vec3, 8> corners;
  Frame frame;
  Vec2 lo, hi;
  double slack = 0, margin = 0;

  // Made current for (receiver, n): the states start afresh when either changes.
  void use(std::uint64_t id, const scene::Scene& scene, double extent, int r, const Vec3& normal) {
    if (owner == id && receiver == r && n == normal) return;
    if (owner != id) {
      owner = id;
      stamp.assign(scene.faces.size(), 0);
      state.assign(scene.faces.size(), 0);
      wall.assign(scene.faces.size(), 0);
      generation = 0;
    }
    receiver = r;
    n = normal;
    if (++generation == 0) {
      std::fill(stamp.begin(), stamp.end(), 0);
      generation = 1;
    }
    const scene::Face& face = scene.faces[std::size_t(r)];
    frame = face.frame;
    lo = hi = face.local.empty() ? Vec2{0, 0} : face.local[0];
    for (const Vec2& q : face.local) {
      lo = {std::min(lo.x, q.x), std::min(lo.y, q.y)};
      hi = {std::max(hi.x, q.x), std::max(hi.y, q.y)};
    }
    // Both relative to the scene's largest coordinate (exact_direct_internal.h).
    slack = kRegionSlack * extent;
    margin = kRegionMargin * extent;
    int k = 0;
    for (const double h : {-slack, slack})
      for (const double a : {lo.x - slack, hi.x + slack})
        for (const double b : {lo.y - slack, hi.y + slack})
          corners[std::size_t(k++)] = frame.to_world({a, b}) + frame.n * h;
  }
  bool holds(const Vec3& x) const {
    const Vec2 l = frame.to_local(x);
    const double h = frame.height(x), s = 0.5 * slack;
    return std::abs(h) <= s && l.x >= lo.x - s && l.x <= hi.x + s && l.y >= lo.y - s &&
           l.y <= hi.y + s;
  }
  std::int8_t& of(int emitter) {
    const std::size_t e = std::size_t(emitter);
    if (stamp[e] != generation) stamp[e] = generation, state[e] = 0, wall[e] = 0;
    return state[e];
  }
  std::int8_t& wall_of(int emitter) {
    of(emitter);
    return wall[std::size_t(emitter)];
  }
};

}  // namespace

double ExactDirect::visible_form_factor(const Vec3& x, const Vec3& n, int receiver, int emitter,
                                        ExactDirectCounters* counters) const {
  return factor(x, n, receiver, emitter, counters, false);
}

double ExactDirect::factor(const Vec3& x, const Vec3& n, int receiver, int emitter,
                           ExactDirectCounters* counters, bool in_doubles,
                           SharedWalk* shared) const {
  PENUMBRA_CHECK(emitter >= 0 && emitter < int(scene.faces.size()));
  if (emitter == receiver) return 0;  // a planar face does not see itself
  const scene::Face& e_face = scene.faces[emitter];
  const EmitterData& ed = impl->emitters[emitter];
  if (e_face.vertices.size() < 3) return 0;

  // An emitter hidden from the whole receiver face by one piece: the 0
  // that the umbra test at that piece would give (receiver_cull).
  thread_local ReceiverCull cull;
  const bool use_cull = options.receiver_cull && options.umbra_test && receiver >= 0 &&
                        receiver < int(scene.faces.size());
  if (use_cull) {
    cull.use(impl->id, scene, impl->scene_extent, receiver, n);
    if (cull.of(emitter) == ReceiverCull::kHidden && cull.holds(x)) {
      if (counters) {
        ++counters->umbrae;
        ++counters->receiver_umbrae;
      }
      return 0;
    }
  }
  // After an umbra at face f: does one of f's pieces hide the emitter from
  // all of the receiver face? (The first few hiders are tried.)
  auto learn = [&](int f) {
    if (!use_cull || f < 0) return;
    std::int8_t& st = cull.of(emitter);
    if (st == ReceiverCull::kHidden || st >= ReceiverCull::kMaxTries) return;
    const FaceData& fd = impl->faces[std::size_t(f)];
    if (f == receiver || f == emitter) return;
    for (std::size_t k = 0; k < fd.pieces.size(); ++k)
      if (piece_hides_region(fd.pieces[k], fd.piece_planes[k], ed, cull.corners.data(),
                             cull.corners.size(), n, cull.margin)) {
        st = ReceiverCull::kHidden;
        return;
      }
    ++st;
  };
  // The face that last hid the emitter, tested in closed form before the
  // cone and the clipping: if a piece of it hides the emitter from x with
  // margins (piece_hides_region, x the region), the cache's umbra test
  // below would answer 0 with it.
  if (cached_hider_hides(&x, 1, n, receiver, emitter)) {
    if (counters) {
      ++counters->umbrae;
      ++counters->cached_umbrae;
    }
    learn(hider_cache(impl->id, scene.faces.size()).hider[std::size_t(emitter)]);
    return 0;
  }
  // wall_cull: the concave face that last hid the emitter, as a whole, for
  // the receiver face and for x.
  const bool use_wall = in_doubles && options.wall_cull && options.umbra_test;
  auto learn_wall = [&](int f) {
    if (!use_cull || f < 0) return;
    std::int8_t& st = cull.wall_of(emitter);
    if (st == ReceiverCull::kHidden || st >= ReceiverCull::kMaxTries) return;
    st = polygon_hides_region(scene.faces[std::size_t(f)], ed, cull.corners.data(),
                              cull.corners.size(), n, cull.margin)
             ? ReceiverCull::kHidden
             : std::int8_t(st + 1);
  };
  if (use_wall) {
    if (use_cull && cull.wall_of(emitter) == ReceiverCull::kHidden && cull.holds(x)) {
      if (counters) ++counters->wall_umbrae;
      return 0;
    }
    if (cached_wall_hides(&x, 1, n, receiver, emitter)) {
      if (counters) ++counters->wall_umbrae;
      learn_wall(hider_cache(impl->id, scene.faces.size()).wall[std::size_t(emitter)]);
      return 0;
    }
  }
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
  cone_sides(ed, x, side);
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

  // A concave face wholly strictly between x's level and the emitter's
  // plane, and in front of x, projects to one simple polygon: the boolean
  // gets that instead of the union of its triangles' hulls (a comb's 81
  // triangles share diagonals that rounding pulls a few ulps apart, and
  // the sweep pays for every sliver between them), if the projected
  // doubles still make a simple polygon (exact predicates). Appends it to
  // shadow_points, counter-clockwise, and returns true; false (nothing
  // appended) for a face of one piece or when it is not such a polygon. Its
  // pieces are still projected for the umbra tests, which need convex hulls
  // (the union of the hulls covers what the polygon covers, up to those
  // slivers, so they answer 0 only where the polygon's boolean would).
  auto whole_polygon = [&](int f) {
    if (impl->faces[std::size_t(f)].pieces.size() <= 1) return false;
    const std::vector<Vec3>& verts = scene.faces[std::size_t(f)].vertices;
    for (const Vec3& p : verts) {
      const Vec3 d = p - x;
      if (!(dot(d, ef.n) + hx > 0 && dot(d, ef.n) < 0 && dot(d, n) > 0)) return false;
    }
    std::vector<FilteredPoint2>& check = scratch.simple_check;
    check.clear();
    for (const Vec3& p : verts) {
      const Vec3 d = p - x;
      const double s = hx / -dot(d, ef.n);
      check.emplace_back(xl.x + dot(d, ef.u) * s, xl.y + dot(d, ef.v) * s);
    }
    if (!CGAL::is_simple_2(check.begin(), check.end(), Filtered())) return false;
    const bool ccw =
        CGAL::orientation_2(check.begin(), check.end(), Filtered()) == CGAL::COUNTERCLOCKWISE;
    for (std::size_t i = 0; i < check.size(); ++i) {
      const FilteredPoint2& q = check[ccw ? i : check.size() - 1 - i];
      shadow_points.push_back({q.x(), q.y()});
    }
    return true;
  };

  // Everything one face contributes: its pieces' projections, appended to
  // `shadows` in piece order. True if one of them covers the whole emitter
  // (and options.umbra_test): the answer is then exactly 0, and `f` is
  // kept as this emitter's hider.
  // The emitter's part in front of x as convex pieces, for the
  // subtraction in doubles: itself, or a concave one's triangles, each
  // clipped to x's front.
  auto emitter_pieces = [&](std::vector<std::vector<Vec2>>& out) {
    out.clear();
    // A convex emitter wholly in front of x is its own one piece: its
    // local polygon, made by the same to_local once (scene.cpp), so the
    // same doubles as converting its corners here.
    if (!ed.convex_polygon.empty() && !any_behind) {
      if (!ed.local_ccw.empty()) out.push_back(ed.local_ccw);
      return;
    }
    std::vector<std::vector<Vec3>> parts;
    if (!ed.convex_polygon.empty()) {
      parts.push_back(e_face.vertices);
    } else {
      for (const auto& t : e_face.triangles)
        parts.push_back({e_face.vertices[std::size_t(t[0])], e_face.vertices[std::size_t(t[1])],
                         e_face.vertices[std::size_t(t[2])]});
    }
    for (std::vector<Vec3>& part : parts) {
      if (any_behind) part = clip_polygon(part, x, n);
      std::vector<Vec2> p;
      for (const Vec3& q : part) p.push_back(ef.to_local(q));
      if (signed_area(p) < 0) std::reverse(p.begin(), p.end());
      if (p.size() >= 3 && signed_area(p) > 0) out.push_back(std::move(p));
    }
  };
  const double scale = std::max(ed.hi_x - ed.lo_x, ed.hi_y - ed.lo_y);
  const double eps = 1e-13 * scale;
  // Subtracts the hulls shadows[from, end) from the pieces `left` in
  // doubles (subtract_hull_doubles); false if they grow past
  // kMaxDoublePieces.
  auto subtract = [&](std::vector<std::vector<Vec2>>& left, std::size_t from) {
    std::vector<std::vector<Vec2>>& next = scratch.next;
    for (std::size_t i = from; i < shadows.size(); ++i) {
      const Shadow& sh = shadows[i];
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
      if (left.size() > kMaxDoublePieces) return false;
      if (left.empty()) break;
    }
    return true;
  };
  // wall_cull, while an emitter's last pair found it covered by the union
  // of several faces' shadows (two walls, a wall split at a door): the
  // search subtracts each face's hulls as it meets them, nearest first, and
  // stops when nothing of the emitter is left (the exact light is 0 then:
  // the subtraction in face order would answer 0 or a sliver of rounding).
  bool running = false, running_empty = false;
  std::vector<std::vector<Vec2>>& running_left = scratch.running;

  int umbra_face = -1;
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

    // The subtraction in doubles takes the pieces' hulls only: there the
    // polygon is wanted only if it gives up and the boolean decides, and it
    // is made then (whole_polygon gives the same doubles at any time).
    const std::size_t whole_first = shadow_points.size();
    const bool whole = !in_doubles && whole_polygon(f);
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
      // Most pieces lie inside most side planes (a many-sided lamp's cone
      // has as many): the test clip_in_place starts with, inline, and the
      // call only for a plane that cuts (p - 0 is p, so the same doubles).
      for (std::size_t c = 0; c < ed.clip_sides.size() && rel.size() >= 3; ++c) {
        const Vec3& m = side[std::size_t(ed.clip_sides[c])];
        bool all_in = true;
        for (const Vec3& p : rel) all_in = all_in && dot(p, m) >= 0;
        if (!all_in) clip_in_place(rel, scratch.clipped, scratch.dist, Vec3{}, m);
      }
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
          pb.hi_y >= ed.hi_y && hull_contains_all(&shadow_points[first], count, e_face.local)) {
        umbra_face = f;
        return true;
      }
    }
    // The whole polygon, kept if some piece reaches the emitter's bounds.
    if (whole && shadows.size() > pieces_before)
      wholes.push_back({f, std::uint32_t(whole_first), whole_count});
    if (running && shadows.size() > pieces_before) {
      if (!subtract(running_left, pieces_before)) {
        running = false;  // too many pieces: the subtraction in face order decides
      } else if (running_left.empty()) {
        running_empty = true;
        return true;
      }
    }
    return false;
  };

  bool umbra = false;
  const bool use_cache = options.hider_cache && options.umbra_test;
  HiderCache* cache = use_cache ? &hider_cache(impl->id, scene.faces.size()) : nullptr;
  if (use_cache) {
    const int h = cache->hider[std::size_t(emitter)];
    if (h >= 0) {
      if (project_face(h)) {
        if (counters) {
          ++counters->umbrae;
          ++counters->cached_umbrae;
        }
        learn(h);
        return 0;
      }
      shadows.clear();
      shadow_points.clear();
      wholes.clear();
    }
  }
  if (use_wall && cache && cache->covered[std::size_t(emitter)]) {
    emitter_pieces(running_left);
    running = !running_left.empty();
  }
  if (options.bvh_cull) {
    if (shared && shared->count > 1) {
      // The faces every point of the batch could need, found once
      // (SharedWalk); this point's tests are project_face's, as below.
      if (!shared->walked) walk_for_all(*shared);
      for (const int f : shared->faces)
        if ((umbra = project_face(f))) break;
    } else {
      // The node tests: the whole-face tests above, for a box (box_reaches).
      std::vector<HalfSpace>& cone = scratch.cone;
      node_tests(ef, ed, x, n, impl->scene_extent, side, cone);
      auto keep = [&](const Bounds3& b) {
        if (!b.overlaps(pyramid)) return false;
        for (const HalfSpace& h : cone)
          if (!box_reaches(b, x, h)) return false;
        return true;
      };
      umbra =
          impl->tree->search(x, keep, project_face, counters ? &counters->nodes_visited : nullptr);
    }
    // Back into face order (each face is in one leaf, so once in the
    // shared list too; its pieces in order).
    std::sort(shadows.begin(), shadows.end(), [](const Shadow& a, const Shadow& b) {
      return a.face < b.face || (a.face == b.face && a.piece < b.piece);
    });
  } else {
    const int face_count = int(scene.faces.size());
    for (int f = 0; f < face_count && !umbra; ++f) umbra = project_face(f);
  }
  if (umbra && running_empty) {
    if (counters) ++counters->wall_umbrae;
    return 0;
  }
  if (umbra) {
    // The boolean would find nothing of the emitter left (every point of it
    // is in this hull, so in the union): exactly 0, as it would return.
    if (counters) ++counters->umbrae;
    if (use_cache) cache->hider[std::size_t(emitter)] = umbra_face;
    learn(umbra_face);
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
    std::vector<std::vector<Vec2>>& left = scratch.left;
    emitter_pieces(left);
    const bool gave_up = !subtract(left, 0);
    if (!gave_up && use_wall && cache) cache->covered[std::size_t(emitter)] = left.empty();
    if (!gave_up && left.empty() && use_wall && cache) {
      // Nothing left: keep the concave face with the most pieces among the
      // shadows as the emitter's wall (shadows are in face order).
      int best = -1;
      std::size_t best_count = 1;
      for (std::size_t i = 0; i < shadows.size();) {
        std::size_t j = i;
        while (j < shadows.size() && shadows[j].face == shadows[i].face) ++j;
        if (impl->faces[std::size_t(shadows[i].face)].pieces.size() > 1 && j - i > best_count)
          best = shadows[i].face, best_count = j - i;
        i = j;
      }
      if (best >= 0) {
        cache->wall[std::size_t(emitter)] = best;
        learn_wall(best);
      }
    }
    if (!gave_up) {
      double f = 0;
      std::vector<Vec3>& contour = scratch.contour;
      for (const std::vector<Vec2>& p : left) {
        contour.clear();
        for (const Vec2& q : p) contour.push_back(ef.to_world(q));
        f += lambert_contour_sum(x, n, contour);
      }
      return std::max(0.0, f);
    }
    // Given up: the boolean decides, with the whole polygons project_face
    // left out, of the faces that have a piece here (as it keeps them).
    for (std::size_t i = 0; i < shadows.size(); ++i) {
      if (i > 0 && shadows[i - 1].face == shadows[i].face) continue;
      const std::size_t first = shadow_points.size();
      if (whole_polygon(shadows[i].face))
        wholes.push_back({shadows[i].face, std::uint32_t(first),
                          std::uint32_t(shadow_points.size() - first)});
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

  return boolean_factor(x, n, ef, ed, e_face.local, any_behind, shadows, shadow_points, wholes);
}

// Whether a piece of the face that last hid `emitter` (this thread's hider
// cache) hides it from every point of x[0, count), with margins beyond the
// rounding of the per-point umbra test (piece_hides_region): then that
// test, run by the cache at each point, answers 0 with it.
bool ExactDirect::cached_hider_hides(const Vec3* x, std::size_t count, const Vec3& n,
                                     int receiver, int emitter) const {
  if (!options.hider_cache || !options.umbra_test) return false;
  const int h = hider_cache(impl->id, scene.faces.size()).hider[std::size_t(emitter)];
  if (h < 0 || h == receiver || h == emitter) return false;
  double r = impl->scene_extent;
  for (std::size_t k = 0; k < count; ++k) r = std::max(r, max_abs_coordinate(x[k]));
  const FaceData& fd = impl->faces[std::size_t(h)];
  const EmitterData& ed = impl->emitters[std::size_t(emitter)];
  for (std::size_t k = 0; k < fd.pieces.size(); ++k)
    if (piece_hides_region(fd.pieces[k], fd.piece_planes[k], ed, x, count, n, kRegionMargin * r))
      return true;
  return false;
}

bool ExactDirect::cached_wall_hides(const Vec3* x, std::size_t count, const Vec3& n,
                                    int receiver, int emitter) const {
  if (!options.wall_cull || !options.hider_cache || !options.umbra_test) return false;
  const int w = hider_cache(impl->id, scene.faces.size()).wall[std::size_t(emitter)];
  if (w < 0 || w == receiver || w == emitter) return false;
  double r = impl->scene_extent;
  for (std::size_t k = 0; k < count; ++k) r = std::max(r, max_abs_coordinate(x[k]));
  return polygon_hides_region(scene.faces[std::size_t(w)], impl->emitters[std::size_t(emitter)], x,
                              count, n, kRegionMargin * r);
}

Rgb ExactDirect::irradiance(const Vec3& x, const Vec3& n, int receiver,
                            ExactDirectCounters* counters) const {
  return irradiance_impl(x, n, receiver, counters, false);
}

Rgb ExactDirect::irradiance_in_doubles(const Vec3& x, const Vec3& n, int receiver,
                                       ExactDirectCounters* counters) const {
  return irradiance_impl(x, n, receiver, counters, true);
}

void ExactDirect::irradiance_in_doubles(const Vec3* x, std::size_t count, const Vec3& n,
                                        int receiver, Rgb* out) const {
  thread_local SharedWalk walk;
  walk.x = x;
  walk.count = count;
  walk.n = n;
  for (std::size_t k = 0; k < count; ++k) out[k] = Rgb();
  // Emitter by emitter, each point's sum in the order of irradiance_impl.
  for (int e : emitters) {
    if (e == receiver) continue;
    // Hidden from all of them by the face that last hid it: each point's
    // own test would answer 0 (and add nothing).
    if (count > 1 &&
        (cached_hider_hides(x, count, n, receiver, e) || cached_wall_hides(x, count, n, receiver, e)))
      continue;
    walk.emitter = e;
    walk.walked = false;
    for (std::size_t k = 0; k < count; ++k) {
      const double f = factor(x[k], n, receiver, e, nullptr, true, &walk);
      if (f > 0) out[k] += scene.material_of(e).exitance * f;
    }
  }
  for (std::size_t k = 0; k < count; ++k) add_point_lights(x[k], n, receiver, out[k]);
}

Rgb ExactDirect::irradiance_impl(const Vec3& x, const Vec3& n, int receiver,
                                 ExactDirectCounters* counters, bool in_doubles) const {
  Rgb h;
  for (int e : emitters) {
    if (e == receiver) continue;
    double f = factor(x, n, receiver, e, counters, in_doubles);
    if (f > 0) h += scene.material_of(e).exitance * f;
  }
  add_point_lights(x, n, receiver, h);
  return h;
}

}  // namespace penumbra::transport
