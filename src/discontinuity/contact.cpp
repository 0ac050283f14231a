// Contact and intersection curves (Heckbert 1992, section 2.2; Baum et al.
// 1991). See contact.h for what is found and docs/contact-curves.md for the
// tolerance and the cost.
//
// For a receiver A and another face B, both planar, not coplanar, the
// candidate line is L = plane(A) ∩ plane(B), parametrized by t along the
// unit direction d = nA x nB. Two sets of intervals of t are intersected:
//   front(B): where B reaches just in front of A. This is the limit, as
//     eps -> 0+, of B ∩ {height over A = eps}: crossings of B's boundary with
//     that level, taken along L and paired in order (even-odd, so non-convex
//     B is handled). A vertex within the tolerance of A's plane counts as on
//     it (height 0), so it is below every positive level: an edge from such
//     a vertex to one in front crosses the level at the vertex, and an edge
//     lying in the plane never crosses it. B touching A's plane from behind,
//     or lying in it, gives nothing; B standing on it gives its edge there.
//   interior(A): A's open interior along L, the intersection of the same
//     limits of A ∩ {height over B = +eps} and A ∩ {height over B = -eps}.
//     A boundary edge of A lying on L (within the tolerance of B's plane) is
//     in only one of the two: it is dropped, as it is a mesh edge already.
// What is left, less pieces no longer than the tolerance, is the contact
// segment on A. Everything is decided on the snapped heights, so the two
// passes agree on which vertices are on which plane.
#include "discontinuity/contact.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "geometry/polygon.h"

namespace penumbra::discontinuity {
namespace {

using Interval = std::pair<double, double>;

// Below this sine of the angle between the planes the line L is
// undetermined. Two faces that reach through each other's planes by more
// than the tolerance, and are at most the scene's diagonal wide, meet at a
// sine of at least ~1e-6 (kContactTolerance), far above this.
constexpr double kParallelSine = 1e-12;

// Signed heights of `poly` over the plane of `frame`, with those within
// `tolerance` set to exactly 0.
void snapped_heights(const std::vector<Vec3>& poly, const Frame& frame, double tolerance,
                     std::vector<double>& h) {
  h.resize(poly.size());
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const double v = frame.height(poly[i]);
    h[i] = std::abs(v) <= tolerance ? 0.0 : v;
  }
}

// The limit intervals along L of `poly` ∩ {height = side * eps}, eps -> 0+
// (side = +1 or -1): the vertices strictly on that side are "in"; an edge
// from an in vertex to one that is not crosses the level at the other end if
// that end is on the plane (height 0), else where the height is 0. The
// crossings, sorted along L and paired, bound the intervals (even-odd rule:
// a simple polygon's boundary crosses a generic level line an even number of
// times). Touching or overlapping intervals are merged.
std::vector<Interval> level_intervals(const std::vector<Vec3>& poly, const std::vector<double>& h,
                                      double side, const Vec3& origin, const Vec3& d) {
  std::vector<double> t;
  const std::size_t n = poly.size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = (i + 1) % n;
    const bool in_i = side * h[i] > 0, in_j = side * h[j] > 0;
    if (in_i == in_j) continue;
    const std::size_t out = in_i ? j : i;
    Vec3 p;
    if (h[out] == 0)
      p = poly[out];
    else
      p = poly[i] + (poly[j] - poly[i]) * (h[i] / (h[i] - h[j]));
    t.push_back(dot(p - origin, d));
  }
  std::sort(t.begin(), t.end());
  std::vector<Interval> out;
  for (std::size_t k = 0; k + 1 < t.size(); k += 2) {
    if (!out.empty() && t[k] <= out.back().second)
      out.back().second = std::max(out.back().second, t[k + 1]);
    else
      out.push_back({t[k], t[k + 1]});
  }
  return out;
}

// The intersection of two sorted lists of disjoint intervals.
std::vector<Interval> intersect(const std::vector<Interval>& a, const std::vector<Interval>& b) {
  std::vector<Interval> out;
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const double lo = std::max(a[i].first, b[j].first);
    const double hi = std::min(a[i].second, b[j].second);
    if (lo < hi) out.push_back({lo, hi});
    if (a[i].second < b[j].second)
      ++i;
    else
      ++j;
  }
  return out;
}

bool has(const std::vector<double>& h, bool positive) {
  for (double v : h)
    if (positive ? v > 0 : v < 0) return true;
  return false;
}

// The contact segments on `receiver` from `other` (appended). Scratch
// vectors are passed in to spare allocations.
// A curve the geometry alone makes on face `receiver` (local end points a,
// b) because of face `other`: no emitter, no wedge vertex or edge.
CriticalSegment geometric_curve(int receiver, int other, const Vec2& a, const Vec2& b, int degree,
                                CurveKind kind) {
  CriticalSegment seg;
  seg.face = receiver;
  seg.a = a;
  seg.b = b;
  seg.degree = degree;
  seg.emitter = kNoEmitter;
  seg.kind = kind;
  seg.occluder = other;
  seg.vertex = -1;
  seg.edge = -1;
  return seg;
}

void contact_pair(const scene::Scene& scene, int receiver, int other, double tolerance,
                  std::vector<double>& ha, std::vector<double>& hb,
                  std::vector<CriticalSegment>& out) {
  const scene::Face& a = scene.faces[std::size_t(receiver)];
  const scene::Face& b = scene.faces[std::size_t(other)];
  snapped_heights(b.vertices, a.frame, tolerance, hb);
  // B must reach in front of A, and reach A's plane.
  if (!has(hb, true)) return;
  bool reaches = false;
  for (double v : hb) reaches = reaches || v <= 0;
  if (!reaches) return;
  // A must reach both sides of B's plane to have interior points on L.
  snapped_heights(a.vertices, b.frame, tolerance, ha);
  if (!has(ha, true) || !has(ha, false)) return;

  const Vec3 nxn = cross(a.frame.n, b.frame.n);
  const double sine = length(nxn);
  if (!(sine > kParallelSine)) return;
  const Vec3 d = nxn / sine;
  // A point of L: the point nearest to a point r of B near A's plane (the
  // vertex of B nearest to it), so that the correction is small and t stays
  // well conditioned: r + alpha nA + gamma nB with
  //   alpha + gamma c = -height_A(r),  alpha c + gamma = -height_B(r).
  std::size_t nearest = 0;
  for (std::size_t i = 1; i < hb.size(); ++i)
    if (std::abs(a.frame.height(b.vertices[i])) < std::abs(a.frame.height(b.vertices[nearest])))
      nearest = i;
  const Vec3 r = b.vertices[nearest];
  const double c = dot(a.frame.n, b.frame.n);
  const double ra = -a.frame.height(r), rb = -b.frame.height(r);
  const double det = sine * sine;  // 1 - c^2
  const double alpha = (ra - c * rb) / det, gamma = (rb - c * ra) / det;
  const Vec3 origin = r + a.frame.n * alpha + b.frame.n * gamma;

  const auto front = level_intervals(b.vertices, hb, +1, origin, d);
  if (front.empty()) return;
  const auto inside = intersect(level_intervals(a.vertices, ha, +1, origin, d),
                                level_intervals(a.vertices, ha, -1, origin, d));
  for (const Interval& s : intersect(front, inside)) {
    if (!(s.second - s.first > tolerance)) continue;
    out.push_back(geometric_curve(receiver, other, a.frame.to_local(origin + d * s.first),
                                  a.frame.to_local(origin + d * s.second), 0, CurveKind::kContact));
  }
}

// For every face A (in parallel, results in face order): the faces whose
// bounds the BVH finds within reach(A) of A's bounding rectangle in its
// plane (grown by `grow`), each other than A handed to pair(A, B, out) in
// index order. Fills stats (pairs tested, segments returned).
template <class Reach, class Pair>
std::vector<CriticalSegment> for_each_receiver(const scene::Scene& scene, const FaceBvh& bvh,
                                               Reach&& reach, double grow, Pair&& pair,
                                               ContactStats* stats) {
  const std::size_t n = scene.faces.size();
  std::vector<std::vector<CriticalSegment>> per_face(n);
  std::vector<std::uint64_t> pairs(n, 0);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t f) {
    const scene::Face& a = scene.faces[f];
    Vec2 lo{INFINITY, INFINITY}, hi{-INFINITY, -INFINITY};
    for (const Vec2& p : a.local) {
      lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
      hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
    }
    lo = lo - Vec2{grow, grow};
    hi = hi + Vec2{grow, grow};
    PlanarRegion region{{a.frame.to_world(lo), a.frame.to_world({hi.x, lo.y}), a.frame.to_world(hi),
                         a.frame.to_world({lo.x, hi.y})},
                        a.frame.n};
    std::vector<int> candidates;
    bvh.query_region(region, reach(a), candidates);
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    for (int g : candidates) {
      if (g == int(f)) continue;
      ++pairs[f];
      pair(int(f), g, per_face[f]);
    }
  });
  std::vector<CriticalSegment> out;
  ContactStats total;
  for (std::size_t f = 0; f < n; ++f) {
    total.pairs += pairs[f];
    out.insert(out.end(), per_face[f].begin(), per_face[f].end());
  }
  total.segments = out.size();
  if (stats) *stats = total;
  return out;
}

}  // namespace

double contact_tolerance(const scene::Scene& scene) {
  Bounds3 bounds;
  for (const scene::Face& f : scene.faces) bounds.extend(polygon_bounds(f.vertices));
  const double diagonal = bounds.empty() ? 0.0 : length(bounds.diagonal());
  return kContactTolerance * (diagonal > 0 ? diagonal : 1.0);
}

std::vector<CriticalSegment> contact_segments(const scene::Scene& scene, const FaceBvh& bvh,
                                              double tolerance, ContactStats* stats) {
  // The query region: A's bounding rectangle in its own frame, grown by the
  // tolerance. A face whose bounds do not meet A's plane within the
  // tolerance, inside that rectangle, cannot touch A's interior.
  return for_each_receiver(
      scene, bvh, [&](const scene::Face&) { return tolerance; }, tolerance,
      [&](int f, int g, std::vector<CriticalSegment>& out) {
        std::vector<double> ha, hb;
        contact_pair(scene, f, g, tolerance, ha, hb, out);
      },
      stats);
}

namespace {

// The pieces of segment pq (in A's frame) inside A's open interior, farther
// than `tolerance` from A's boundary at their middles, appended as degree-1
// proximity segments of A hovered over by `other`.
void clip_to_interior(const scene::Face& a, int receiver, int other, const Vec2& p, const Vec2& q,
                      double tolerance, std::vector<CriticalSegment>& out) {
  const Vec2 d = q - p;
  const double len = length(d);
  if (!(len > tolerance)) return;
  // Parameters where pq crosses A's edges.
  std::vector<double> cuts{0.0, 1.0};
  const std::size_t n = a.local.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 &u = a.local[i], &v = a.local[(i + 1) % n];
    const Vec2 e = v - u;
    const double den = d.x * e.y - d.y * e.x;
    if (den == 0) continue;  // parallel: an overlap is on the boundary, dropped below
    const Vec2 w = u - p;
    const double t = (w.x * e.y - w.y * e.x) / den, s = (w.x * d.y - w.y * d.x) / den;
    if (t > 0 && t < 1 && s >= 0 && s <= 1) cuts.push_back(t);
  }
  std::sort(cuts.begin(), cuts.end());
  double start = -1;  // the start of the piece being kept, -1: none
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
    const Vec2 mid = p + d * (0.5 * (cuts[k] + cuts[k + 1]));
    const bool inside = (cuts[k + 1] - cuts[k]) * len > tolerance && point_in_polygon(a.local, mid) &&
                        distance_to_boundary(a.local, mid) > tolerance;
    if (inside && start < 0) start = cuts[k];
    if ((!inside || k + 2 == cuts.size()) && start >= 0) {
      const double end = inside ? cuts[k + 1] : cuts[k];
      if ((end - start) * len > tolerance) {
        out.push_back(geometric_curve(receiver, other, p + d * start, p + d * end, 1, CurveKind::kProximity));
      }
      start = -1;
    }
  }
}

// The polygon `poly` offset by delta[k] at vertex k (outwards for delta > 0,
// inwards for delta < 0; one sign for all) with mitred corners: each edge's
// offset line runs at distance delta[k] from it at vertex k and delta[k+1]
// at vertex k+1, and at vertex k both adjacent lines pass through
// poly[k] + bisector * delta[k] / c, at distance delta[k] from both edges.
// With one delta for every vertex these are the intersections of the offset
// lines of adjacent edges. Empty if some |delta| exceeds a quarter of an
// edge it ends, where mitres could fold.
std::vector<Vec2> offset_polygon(const std::vector<Vec2>& poly, const std::vector<double>& delta) {
  const std::size_t n = poly.size();
  const double orientation = signed_area(poly) > 0 ? 1 : -1;
  std::vector<Vec2> normal(n);  // outward unit normal of edge k -> k+1
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2 e = poly[(k + 1) % n] - poly[k];
    const double len = length(e);
    if (!(std::abs(delta[k]) <= 0.25 * len && std::abs(delta[(k + 1) % n]) <= 0.25 * len)) return {};
    normal[k] = Vec2{e.y, -e.x} * (orientation / len);
  }
  std::vector<Vec2> out(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2 &m0 = normal[(k + n - 1) % n], &m1 = normal[k];
    const Vec2 bisector = m0 + m1;
    const double c = dot(bisector, m1);
    // The mitre point p + t b with (t b) . m1 = delta; collinear edges (or
    // a corner too sharp to mitre) take the plain offset of the vertex.
    out[k] = c > 0.5 ? poly[k] + bisector * (delta[k] / c) : poly[k] + m1 * delta[k];
  }
  return out;
}

}  // namespace

std::vector<CriticalSegment> proximity_segments(const scene::Scene& scene, const FaceBvh& bvh,
                                                double tolerance, ContactStats* stats) {
  // Faces whose bounds come within kProximityRatio of A's diameter of A's
  // rectangle in its plane: every face close enough to hover over A.
  return for_each_receiver(
      scene, bvh, [](const scene::Face& a) { return kProximityRatio * polygon_diameter(a.vertices); }, 0.0,
      [&](int f, int g, std::vector<CriticalSegment>& out) {
        const scene::Face &a = scene.faces[std::size_t(f)], &b = scene.faces[std::size_t(g)];
        if (!(length(cross(a.frame.n, b.frame.n)) <= kProximityTiltSine)) return;
        // The gap at each of B's vertices: all in front of A, none touching
        // (contact_segments takes those), none farther than the limit.
        const double limit =
            kProximityRatio * std::min(polygon_diameter(a.vertices), polygon_diameter(b.vertices));
        std::vector<double> gap(b.vertices.size());
        double lo = INFINITY, hi = -INFINITY;
        for (std::size_t k = 0; k < gap.size(); ++k) {
          gap[k] = a.frame.height(b.vertices[k]);
          lo = std::min(lo, gap[k]);
          hi = std::max(hi, gap[k]);
        }
        if (!(lo > tolerance && hi <= limit)) return;
        // Parallel within the tolerance: one gap (B's first vertex's), so
        // that rounding in the heights does not bend the rings.
        if (hi - lo <= tolerance) std::fill(gap.begin(), gap.end(), gap[0]);
        // The outline and its offsets a few local gaps out and in: the
        // strips between them hold the steep part of the light, so that the
        // elements beyond have their DOFs where it is level again. Under a
        // tilted B the gap, and the strip, grow linearly along B's edges.
        const std::vector<Vec2> outline = to_local(a.frame, b.vertices);
        auto add_ring = [&](const std::vector<Vec2>& ring) {
          for (std::size_t k = 0; k < ring.size(); ++k)
            clip_to_interior(a, f, g, ring[k], ring[(k + 1) % ring.size()], tolerance, out);
        };
        add_ring(outline);
        std::vector<double> delta(gap.size());
        for (double gaps = kProximityStrip; gaps >= kProximityInnermostRing; gaps /= 2)
          for (double side : {1.0, -1.0}) {
            for (std::size_t k = 0; k < gap.size(); ++k) delta[k] = side * gaps * gap[k];
            add_ring(offset_polygon(outline, delta));
          }
      },
      stats);
}

std::size_t snap_to_contacts(const scene::Scene& scene,
                             const std::vector<CriticalSegment>& contacts, double tolerance,
                             std::vector<CriticalSegment>& segments) {
  // Per face, a uniform grid over the bounds of its contact segments (grown
  // by the tolerance), so that each end point is compared with the few
  // contact segments near it: the cost stays linear in the number of
  // segments when a face holds many contacts (a floor under many boxes).
  struct Grid {
    Vec2 lo, cell;
    int nx = 0, ny = 0;
    std::vector<std::vector<int>> cells;
  };
  std::vector<std::vector<int>> of_face(scene.faces.size());
  for (std::size_t i = 0; i < contacts.size(); ++i)
    of_face[std::size_t(contacts[i].face)].push_back(int(i));
  std::vector<Grid> grids(scene.faces.size());
  auto box_of = [&](const CriticalSegment& c, Vec2& lo, Vec2& hi) {
    lo = {std::min(c.a.x, c.b.x) - tolerance, std::min(c.a.y, c.b.y) - tolerance};
    hi = {std::max(c.a.x, c.b.x) + tolerance, std::max(c.a.y, c.b.y) + tolerance};
  };
  for (std::size_t f = 0; f < scene.faces.size(); ++f) {
    if (of_face[f].empty()) continue;
    Grid& g = grids[f];
    Vec2 lo{INFINITY, INFINITY}, hi{-INFINITY, -INFINITY};
    for (int i : of_face[f]) {
      Vec2 a, b;
      box_of(contacts[std::size_t(i)], a, b);
      lo = {std::min(lo.x, a.x), std::min(lo.y, a.y)};
      hi = {std::max(hi.x, b.x), std::max(hi.y, b.y)};
    }
    const int side = std::clamp(int(std::sqrt(double(of_face[f].size()))) + 1, 1, 256);
    g.lo = lo;
    g.nx = g.ny = side;
    g.cell = {(hi.x - lo.x) / side, (hi.y - lo.y) / side};
    g.cells.resize(std::size_t(side * side));
    for (int i : of_face[f]) {
      Vec2 a, b;
      box_of(contacts[std::size_t(i)], a, b);
      const int x0 = std::clamp(int((a.x - lo.x) / g.cell.x), 0, side - 1);
      const int x1 = std::clamp(int((b.x - lo.x) / g.cell.x), 0, side - 1);
      const int y0 = std::clamp(int((a.y - lo.y) / g.cell.y), 0, side - 1);
      const int y1 = std::clamp(int((b.y - lo.y) / g.cell.y), 0, side - 1);
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) g.cells[std::size_t(y * side + x)].push_back(i);
    }
  }
  std::size_t moved = 0;
  auto snap = [&](const Grid& g, Vec2& p) {
    if (p.x < g.lo.x || p.y < g.lo.y) return;
    const int x = int((p.x - g.lo.x) / g.cell.x), y = int((p.y - g.lo.y) / g.cell.y);
    if (!(x >= 0 && x < g.nx && y >= 0 && y < g.ny)) return;
    // The nearest contact segment within the tolerance, by index on ties.
    double best = tolerance;
    Vec2 to = p;
    for (int i : g.cells[std::size_t(y * g.nx + x)]) {
      const CriticalSegment& c = contacts[std::size_t(i)];
      const double d = distance_to_segment(p, c.a, c.b);
      if (!(d <= best)) continue;
      best = d;
      if (length(p - c.a) <= tolerance) {
        to = c.a;
      } else if (length(p - c.b) <= tolerance) {
        to = c.b;
      } else {
        const Vec2 ab = c.b - c.a;
        const double u = std::clamp(dot(p - c.a, ab) / dot(ab, ab), 0.0, 1.0);
        to = c.a + ab * u;
      }
    }
    if (!(to == p)) {
      p = to;
      ++moved;
    }
  };
  for (CriticalSegment& s : segments) {
    if (s.kind == CurveKind::kContact || of_face[std::size_t(s.face)].empty()) continue;
    const Grid& g = grids[std::size_t(s.face)];
    snap(g, s.a);
    snap(g, s.b);
  }
  return moved;
}

}  // namespace penumbra::discontinuity
