// Exact direct illumination by back-projection (T. Nishita and E. Nakamae,
// "Half-tone representation of 3-D objects illuminated by area sources or
// polyhedron sources", COMPSAC 1983; G. Drettakis and E. Fiume, "A fast shadow
// algorithm for area light sources using backprojection", SIGGRAPH 1994,
// section 3; DESIGN.md "Exact direct illumination").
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
//   4. Lambert's contour formula over the boundaries of what is left (outer
//      boundaries counter-clockwise, holes clockwise, so the linear contour sum
//      gives outer minus holes directly) is the visible form factor.
//
// Thread safety: the constructor precomputes plain doubles only; every CGAL
// object (the lazy exact kernel's reference-counted numbers are not safe to
// share between threads) is created and destroyed inside one call.
#include "transport/exact_direct.h"

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_set_2.h>
#include <CGAL/Polygon_with_holes_2.h>
#include <CGAL/convex_hull_2.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>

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

// The culling cone is built on the emitter's convex hull pushed outward by this
// fraction of its size: projections of occluders are clipped to that cone, so
// a blocker wider than the pyramid projects to a polygon that covers the emitter
// with room to spare, and the exact difference is then exactly empty (full
// umbra is exactly 0, not a sliver of rounding error).
constexpr double kConeMargin = 1e-3;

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
  // Faces with some vertex strictly in front of the emitter's plane: the only
  // ones that can come between it and a point that sees it. Precomputed for
  // emitting faces only (O(emitters x faces)); for a face that does not emit,
  // every face is a candidate and the per-query tests do the culling.
  bool has_candidates = false;
  std::vector<int> candidates;
};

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

}  // namespace

struct ExactDirect::Impl {
  std::vector<FaceData> faces;
  std::vector<EmitterData> emitters;
};

ExactDirect::ExactDirect(const scene::Scene& scene_) : scene(scene_), impl(new Impl) {
  const int m = int(scene.faces.size());
  impl->faces.resize(m);
  for (int f = 0; f < m; ++f) {
    const scene::Face& face = scene.faces[f];
    FaceData& d = impl->faces[f];
    d.bounds = polygon_bounds(face.vertices);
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
    for (int f = 0; f < m; ++f) {
      if (f == e) continue;
      bool in_front = false;
      for (const Vec3& p : scene.faces[f].vertices)
        if (face.frame.height(p) > 0) in_front = true;
      if (in_front) d.candidates.push_back(f);
    }
  }
}

ExactDirect::~ExactDirect() { delete impl; }

double ExactDirect::visible_form_factor(const Vec3& x, const Vec3& n, int receiver,
                                        int emitter) const {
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
  std::vector<Vec3> side(nb);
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
  std::vector<ExactPolygon2> shadows;
  std::vector<Vec3> rel;
  std::vector<Vec2> projected;
  const int face_count = int(scene.faces.size());
  const int candidate_count = ed.has_candidates ? int(ed.candidates.size()) : face_count;
  for (int c = 0; c < candidate_count; ++c) {
    const int f = ed.has_candidates ? ed.candidates[c] : c;
    if (f == receiver || f == emitter) continue;
    const FaceData& fd = impl->faces[f];
    if (!fd.bounds.overlaps(pyramid)) continue;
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
    if (!above_plane || !below_x || !front_x) continue;
    bool outside = false;
    for (std::size_t i = 0; i < nb && !outside; ++i) {
      outside = true;
      for (const Vec3& p : verts)
        if (dot(p - x, side[i]) > 0) {
          outside = false;
          break;
        }
    }
    if (outside) continue;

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
      rel = clip_polygon(rel, origin_rel, ef.n);  // on the emitter's side of its plane
      if (rel.size() >= 3) rel = clip_polygon(rel, Vec3{}, n);  // x's front half-space
      for (std::size_t i = 0; i < nb && rel.size() >= 3; ++i)
        rel = clip_polygon(rel, Vec3{}, side[i]);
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
      double lo_x = INFINITY, lo_y = INFINITY, hi_x = -INFINITY, hi_y = -INFINITY;
      for (const Vec2& q : projected) {
        lo_x = std::min(lo_x, q.x), lo_y = std::min(lo_y, q.y);
        hi_x = std::max(hi_x, q.x), hi_y = std::max(hi_y, q.y);
      }
      if (hi_x <= ed.lo_x || lo_x >= ed.hi_x || hi_y <= ed.lo_y || lo_y >= ed.hi_y) continue;
      ExactPolygon2 hull = exact_hull(projected);
      if (!hull.is_empty()) shadows.push_back(std::move(hull));
    }
  }

  // Nothing in the way: Lambert's formula on the emitter itself (it does its
  // own horizon clipping), so the unoccluded case is exactly the plain factor.
  if (shadows.empty()) return point_polygon_form_factor(x, n, e_face.vertices);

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
    // x's tangent plane meets the emitter plane in the line
    //   a + b q.x + c q.y = 0  (q in the emitter frame);
    // keep the side in front of x, as a large convex polygon around the emitter.
    double a = dot(ef.origin - x, n), b = dot(ef.u, n), c = dot(ef.v, n);
    double pad = std::max(ed.hi_x - ed.lo_x, ed.hi_y - ed.lo_y);
    std::vector<Vec2> box{{ed.lo_x - pad, ed.lo_y - pad},
                          {ed.hi_x + pad, ed.lo_y - pad},
                          {ed.hi_x + pad, ed.hi_y + pad},
                          {ed.lo_x - pad, ed.hi_y + pad}};
    ExactPolygon2 front = exact_hull(clip_half_plane(box, a, b, c));
    if (front.is_empty()) return 0;
    visible.intersection(front);
  }

  ExactPolygonSet2 shadow;
  shadow.join(shadows.begin(), shadows.end());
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

Rgb ExactDirect::irradiance(const Vec3& x, const Vec3& n, int receiver) const {
  Rgb h;
  for (int e : emitters) {
    if (e == receiver) continue;
    double f = visible_form_factor(x, n, receiver, e);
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
    bool blocked = false;
    for (int f = 0; f < int(scene.faces.size()) && !blocked; ++f) {
      if (f == receiver) continue;
      const scene::Face& face = scene.faces[f];
      if (!impl->faces[f].bounds.overlaps(seg)) continue;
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
        if (!(has_pos && has_neg)) {
          blocked = true;
          break;
        }
      }
    }
    if (!blocked) h += light.intensity * (cos_theta / r2);
  }
  return h;
}

}  // namespace penumbra::transport
