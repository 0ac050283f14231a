// The search for the occluders between a point and an emitter
// (exact_direct_internal.h): the culling cone's sides seen from the point,
// the BVH's node tests (the whole-face tests of ExactDirect::factor for a
// box), the one walk for a batch of points (walk_for_all), and the
// closed-form tests of whether one convex piece or one face hides an
// emitter from a whole region (piece_hides_region, polygon_hides_region),
// which answer before any search.
#include <cmath>
#include <vector>

#include "geometry/polygon.h"
#include "transport/exact_direct_internal.h"

namespace penumbra::transport {
namespace backprojection {

void cone_sides(const EmitterData& ed, const Vec3& x, std::vector<Vec3>& side) {
  const std::size_t nb = ed.cone_base.size();
  side.resize(nb);
  Vec3 centre;
  for (const Vec3& p : ed.cone_base) centre += p / double(nb);
  for (std::size_t i = 0; i < nb; ++i) {
    Vec3 m = cross(ed.cone_base[i] - x, ed.cone_base[(i + 1) % nb] - x);
    side[i] = dot(centre - x, m) < 0 ? -m : m;
  }
}

void node_tests(const Frame& ef, const EmitterData& ed, const Vec3& x, const Vec3& n, double extent,
                const std::vector<Vec3>& side, std::vector<HalfSpace>& out) {
  const double r = std::max(extent, max_abs_coordinate(x));
  out.clear();
  out.push_back(half_space(ef.n, ef.height(x), r));  // reaches in front of the emitter's plane
  out.push_back(half_space(-ef.n, 0, r));            // below x's level
  out.push_back(half_space(n, 0, r));                // in front of x
  for (const int c : ed.clip_sides) out.push_back(half_space(side[std::size_t(c)], 0, r));
}

}  // namespace backprojection

using namespace backprojection;

// A node that the search from one point k of the batch keeps overlaps k's
// pyramid, so the union of the pyramids' bounds, and reaches each of k's
// half-spaces; so it passes here (test by test, point k among those tried).
// Every face k's own search would give project_face is in the list, in
// another order; project_face then applies k's own whole-face tests, and
// the shadows are sorted into face order after it: the same shadows, and
// the same umbrae (any piece that covers the emitter answers 0; the order
// only decides which is met first, and which face the hider cache keeps).
void ExactDirect::walk_for_all(SharedWalk& w) const {
  const EmitterData& ed = impl->emitters[std::size_t(w.emitter)];
  const Frame& ef = scene.faces[std::size_t(w.emitter)].frame;
  Bounds3 pyramid = ed.bounds;
  w.tests.clear();
  std::size_t per = 0;
  for (std::size_t k = 0; k < w.count; ++k) {
    pyramid.extend(w.x[k]);
    cone_sides(ed, w.x[k], w.side);
    node_tests(ef, ed, w.x[k], w.n, impl->scene_extent, w.side, w.one);
    per = w.one.size();
    w.tests.insert(w.tests.end(), w.one.begin(), w.one.end());
  }
  auto keep = [&](const Bounds3& b) {
    if (!b.overlaps(pyramid)) return false;
    for (std::size_t j = 0; j < per; ++j) {
      bool reaches = false;
      for (std::size_t k = 0; k < w.count && !reaches; ++k)
        reaches = box_reaches(b, w.x[k], w.tests[k * per + j]);
      if (!reaches) return false;
    }
    return true;
  };
  w.faces.clear();
  impl->tree->search(
      w.x[w.count / 2], keep,
      [&](int f) {
        w.faces.push_back(f);
        return false;
      },
      nullptr);
  w.walked = true;
}

}  // namespace penumbra::transport

namespace penumbra::transport::backprojection {

// From a point x of conv(region), the rays to the base's corners c_j cross
// the piece's plane P at q(x, c_j); for a fixed c, x -> q(x, c) is a central
// projection from c (segments to segments, for x on the far side of P), and
// so is c -> q(r, c) from r, so q(x, c) for x in conv(region) and c in the
// base lies in the convex hull of the q(r_i, c_j) of the corners: if every
// q(r_i, c_j) is inside the piece by the margin, the section of x's cone by P
// is. The piece's vertices may lie up to `warp` off P (planarity is
// validated to 1e-5 of a polygon's size): seen from x their central
// projections onto P move by at most warp / sin(angle of the ray to P),
// which the margin takes in (sin_min below bounds that sine, measured from
// the offset vertex, from below for every x of the region). The per-point test then clips the piece to the
// cone (all of the base's side planes, or a subset of them bounding a
// larger cone: the clipped piece still covers the base) and projects it
// onto the emitter's plane: its corners lie on the cone's edges up to
// rounding, so it projects to the base, whose hull contains the emitter's
// corners by kConeMargin of its size, far beyond the rounding (a few ulps
// of the distance from x to the base, checked below).
namespace {

// The tests piece_hides_region and polygon_hides_region share: the plane
// through o with unit normal m (the occluder's vertices `verts` within
// `warp` of it) between the region and the base, by the margin; the base in
// front of every point's tangent plane (so no emitter corner is behind x's
// horizon); the base's push beyond the emitter far above the per-point
// test's rounding. Appends to `q` the crossings q(r_i, c_j) of the plane
// by the rays from the region's corners to the base's, and returns how far
// inside the occluder they must lie (the margin and the warp's reach), or
// NaN when a test fails.
double region_crossings(const Vec3& o, const Vec3& m, const std::vector<Vec3>& verts,
                        const EmitterData& ed, const Vec3* region, std::size_t count,
                        const Vec3& n, double margin, std::vector<Vec3>& q) {
  q.clear();
  if (verts.size() < 3 || count == 0 || ed.cone_base.size() < 3) return NAN;
  double warp = 0;
  for (const Vec3& v : verts) warp = std::max(warp, std::abs(dot(v - o, m)));
  // The cheap tests first (most calls fail one of them): sides, then the
  // tangent planes; lengths only for what passes.
  const double side = dot(region[0] - o, m) > 0 ? 1.0 : -1.0;
  double nearest_region = INFINITY;
  for (std::size_t i = 0; i < count; ++i) {
    const double d = side * dot(region[i] - o, m);
    if (!(d > warp + margin)) return NAN;
    nearest_region = std::min(nearest_region, d);
  }
  for (const Vec3& c : ed.cone_base)
    if (!(side * dot(c - o, m) < -(warp + margin))) return NAN;
  double base_reach2 = 0;
  for (std::size_t i = 0; i < count; ++i)
    for (const Vec3& c : ed.cone_base) {
      if (!(dot(c - region[i], n) > margin)) return NAN;
      base_reach2 = std::max(base_reach2, length_squared(c - region[i]));
    }
  // The base's push beyond the emitter against the per-point test's
  // rounding, about 1e-15 of the distance to it (kBaseReach).
  const double size = std::max(ed.hi_x - ed.lo_x, ed.hi_y - ed.lo_y);
  if (!(kConeMargin * size > kBaseReach * std::sqrt(base_reach2))) return NAN;
  double inside = margin;
  if (warp > 0) {
    double farthest2 = 0;
    for (std::size_t i = 0; i < count; ++i)
      for (const Vec3& v : verts) farthest2 = std::max(farthest2, length_squared(v - region[i]));
    const double sin_min = (nearest_region - warp) / std::sqrt(farthest2);
    inside = margin + warp / sin_min;
  }
  if (!std::isfinite(inside)) return NAN;
  for (std::size_t i = 0; i < count; ++i) {
    const Vec3& r = region[i];
    const double dr = dot(r - o, m);
    for (const Vec3& c : ed.cone_base) {
      const double dc = dot(c - o, m);
      q.push_back(r + (c - r) * (dr / (dr - dc)));
    }
  }
  return inside;
}

// Whether the segment ab and the convex polygon k (counter-clockwise) are
// more than `gap` apart along one of the separating axes of two convex
// sets in the plane: the normals of the segment and of k's edges.
bool apart(const Vec2& a, const Vec2& b, const std::vector<Vec2>& k, double gap) {
  auto split = [&](const Vec2& axis) {
    const double l = length(axis);
    if (!(l > 0)) return false;
    const Vec2 u = axis * (1 / l);
    double slo = std::min(dot(a, u), dot(b, u)), shi = std::max(dot(a, u), dot(b, u));
    double klo = INFINITY, khi = -INFINITY;
    for (const Vec2& p : k) klo = std::min(klo, dot(p, u)), khi = std::max(khi, dot(p, u));
    return slo > khi + gap || klo > shi + gap;
  };
  if (split(Vec2{b.y - a.y, a.x - b.x})) return true;
  for (std::size_t i = 0; i < k.size(); ++i) {
    const Vec2 e = k[(i + 1) % k.size()] - k[i];
    if (split(Vec2{e.y, -e.x})) return true;
  }
  return false;
}

}  // namespace

bool piece_hides_region(const std::vector<Vec3>& piece, const std::array<Vec3, 3>& plane,
                        const EmitterData& ed, const Vec3* region, std::size_t count,
                        const Vec3& n, double margin) {
  Vec3 m = cross(plane[1] - plane[0], plane[2] - plane[0]);
  const double ml = length(m);
  if (!(ml > 0)) return false;
  m = m / ml;
  thread_local std::vector<Vec3> crossings;
  const double inside = region_crossings(plane[0], m, piece, ed, region, count, n, margin, crossings);
  if (!(inside > 0)) return false;
  // The piece's edges as inward normals within P (towards its vertex mean);
  // every vertex on the inner side of every edge (convex, as pieces are).
  Vec3 g;
  for (const Vec3& v : piece) g += v / double(piece.size());
  thread_local std::vector<Vec3> inward;
  inward.clear();
  for (std::size_t k = 0; k < piece.size(); ++k) {
    const Vec3& a = piece[k];
    Vec3 w = cross(m, piece[(k + 1) % piece.size()] - a);
    const double wl = length(w);
    if (!(wl > 0)) {
      inward.push_back(Vec3{});  // a repeated vertex: no edge
      continue;
    }
    w = w / wl;
    if (dot(g - a, w) < 0) w = -w;
    for (const Vec3& v : piece)
      if (dot(v - a, w) < -margin) return false;
    inward.push_back(w);
  }
  for (const Vec3& q : crossings)
    for (std::size_t k = 0; k < piece.size(); ++k)
      if (!(inward[k] == Vec3{}) && !(dot(q - piece[k], inward[k]) > inside)) return false;
  return true;
}

// The crossings' convex hull K inside the face's polygon W (simple, maybe
// concave), in W's frame: K's first corner inside W (even-odd), and every
// edge of W farther than `inside` from K (a separating axis with that gap):
// K is connected and meets no edge of W, so it lies in W.
bool polygon_hides_region(const scene::Face& face, const EmitterData& ed, const Vec3* region,
                          std::size_t count, const Vec3& n, double margin) {
  if (face.local.size() < 3) return false;
  thread_local std::vector<Vec3> crossings;
  const double inside = region_crossings(face.frame.origin, face.frame.n, face.vertices, ed, region,
                                         count, n, margin, crossings);
  if (!(inside > 0)) return false;
  std::vector<Vec2> local;
  local.reserve(crossings.size());
  for (const Vec3& q : crossings) local.push_back(face.frame.to_local(q));
  const std::vector<Vec2> k = convex_hull_double(std::move(local));
  if (k.size() < 3 || !point_in_polygon(face.local, k[0])) return false;
  for (std::size_t i = 0; i < face.local.size(); ++i)
    if (!apart(face.local[i], face.local[(i + 1) % face.local.size()], k, inside)) return false;
  return true;
}

}  // namespace penumbra::transport::backprojection
