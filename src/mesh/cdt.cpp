// Delaunay refinement that leaves thin parts of the domain unrefined for
// angle (cdt.h, refine_outside_thin_parts), for the discontinuity mesher.
//
// Algorithm: Ruppert's refinement (J. Ruppert, "A Delaunay refinement
// algorithm for quality 2-dimensional mesh generation", J. Algorithms 18(3),
// 1995) in the variant that splits a constrained edge only when a
// circumcentre encroaches it (lies inside its diametral circle) or is hidden
// behind it, instead of keeping every constrained edge Gabriel (J. R.
// Shewchuk, "Delaunay refinement algorithms for triangular mesh generation",
// Comput. Geom. 22, 2002, sections 2 and 3). The constrained Delaunay
// triangulation is CGAL's, on the Exact_predicates_inexact_constructions_kernel
// (docs/dependencies.md: the exact one is about 1,000 times slower here); the
// refinement loop is ours, because CGAL's Delaunay_mesher_2 cannot be told
// where not to refine.
//
// Why not CGAL's Delaunay_mesher_2 (mesh_polygon in uniform_mesher.cpp) for
// the discontinuity mesher. Its edge level keeps every constrained edge
// Gabriel, whatever the face criteria: two constraints nearly parallel at a
// distance w (the penumbra between two shadow edges, the shadow strip of a box
// edge 1 mm above the floor) are split into pieces about w long, length / w
// of them; and two constraints leaving a common point at a small angle (the
// shadow of a box edge nearly parallel to a light edge, and the shadow of that
// light edge) into pieces graded down to the point, about log(length / tol) /
// angle of them, or without end (CGAL's clusters next to an angle a little
// over 60 degrees). That is what a 20-degree bound costs there, and it buys
// nothing: the radiosity varies across a penumbra strip, not along it.
// docs/PERFORMANCE.md has the numbers (a floor under 1,980 turned boxes: 18.7
// million elements in 280 s; now 0.24 million).
//
// Thin parts (ThinParts, cdt.h). With h = max_edge * kThinFraction, a point
// is in a thin part when two constraints (segments or boundary pieces) pass
// within h of it, their lines meet at under 60 degrees (or are parallel), and
// it lies between them, in the acute angle of the two lines: a strip
// narrower than about 2h, or the tip of an input angle under 60 degrees out to
// where it is about 2h wide. A triangle whose centroid is in a thin part is
// refined for size only. So is a triangle flat to rounding (an altitude under
// 1e-9 of the coordinates' size): three points of nearly straight
// constraints whose middle one is off the line by an ulp or a snap, such as a
// face of the convex hull of a boundary edge's points; its circumcentre lies
// far beyond its own constrained edges, and nothing inserted anywhere makes
// it better. Every other triangle ends with angles of at least the bound,
// unless the guard below refused its refinement (RefinementStats::refused,
// and then skinny_elsewhere, which the discontinuity mesher reports; both
// zero in the tests and benchmarks).
//
// Why it ends. Ruppert's argument (each new vertex is no closer to the others
// than a constant times the local feature size) needs input angles of at
// least 60 degrees; where two constraints meet at less, triangles near the
// tip are in a thin part and not refined for angle, and strips are never
// refined across. That is an argument, not a proof for every input: the
// Steiner budget (CdtInput::max_steiner_points) stops refinement and sets
// CdtMesh::refinement_stopped, and the guard (CdtInput::min_edge_length)
// refuses a refinement that would make an edge shorter, or a split that
// would invert a face flat to rounding next to the edge split.
#include "mesh/cdt.h"

#include <tbb/parallel_for.h>

#ifndef CGAL_NO_CDT_2_WARNING
#define CGAL_NO_CDT_2_WARNING  // debug builds: no message per constraint intersection
#endif

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Constrained_triangulation_face_base_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <iterator>
#include <map>
#include <numeric>
#include <queue>
#include <set>
#include <tuple>
#include <unordered_map>
#include <utility>
#include <vector>

#include "geometry/polygon.h"
#include "mesh/cdt_internal.h"
#include "util/check.h"

namespace penumbra::mesh {

using detail::edge_key;
using detail::min_triangle_angle;
using detail::walk_constraint;

// ---------------------------------------------------------------------------
// Thin parts.

ThinParts::ThinParts(const CdtInput& in, double h) : h(h) {
  PENUMBRA_CHECK(h > 0);
  const int n = int(in.outer.size());
  std::vector<Vec2> points = in.outer;
  for (const auto& pts : in.edge_points) points.insert(points.end(), pts.begin(), pts.end());
  points.insert(points.end(), in.interior_points.begin(), in.interior_points.end());
  // Boundary pieces between consecutive boundary points, then the segments.
  int next = n;
  for (int k = 0; k < n; ++k) {
    Vec2 prev = in.outer[k];
    const int m = in.edge_points.empty() ? 0 : int(in.edge_points[k].size());
    for (int j = 0; j < m; ++j) {
      const Vec2 p = points[std::size_t(next++)];
      if (p != prev) features.push_back({prev, p});
      prev = p;
    }
    if (in.outer[(k + 1) % n] != prev) features.push_back({prev, in.outer[(k + 1) % n]});
  }
  for (const auto& s : in.segments)
    if (points[std::size_t(s[0])] != points[std::size_t(s[1])])
      features.push_back({points[std::size_t(s[0])], points[std::size_t(s[1])]});
  // Ends where a feature goes on straight: one other feature, and nothing
  // else, leaves the same point in the same direction, within
  // kStraightOnDegrees (boundary pieces between boundary points, the pieces
  // of a curve cut where a curve of another face's mesh ends on it).
  {
    std::map<std::pair<double, double>, std::vector<int>> at;
    for (int f = 0; f < int(features.size()); ++f)
      for (int e = 0; e < 2; ++e)
        at[{features[std::size_t(f)][e].x, features[std::size_t(f)][e].y}].push_back(2 * f + e);
    const double sin_limit = std::sin(kStraightOnDegrees * kPi / 180);
    goes_on.assign(2 * features.size(), false);
    for (const auto& [point, ends] : at)
      for (const int i : ends)
        for (const int j : ends) {
          // Only where nothing else meets (a curve crossing there makes a
          // corner of the strip).
          if (i / 2 == j / 2 || ends.size() != 2) continue;
          // Directions away from the shared point.
          const auto away = [&](int end) {
            const auto& f = features[std::size_t(end / 2)];
            const Vec2 d = end % 2 == 0 ? f[1] - f[0] : f[0] - f[1];
            return d * (1 / length(d));
          };
          const Vec2 di = away(i), dj = away(j);
          if (dot(di, dj) < 0 && std::abs(cross(di, dj)) < sin_limit) goes_on[std::size_t(i)] = true;
        }
  }

  lo = Vec2(INFINITY, INFINITY);
  Vec2 hi(-INFINITY, -INFINITY);
  for (const Vec2& p : points) {
    lo = Vec2(std::min(lo.x, p.x), std::min(lo.y, p.y));
    hi = Vec2(std::max(hi.x, p.x), std::max(hi.y, p.y));
  }
  // Cells about as wide as a feature is long (the median length, at most
  // h), and at least what keeps the grid to about 8 cells per feature and
  // 4096 a side: a search then looks at the few features near the answer,
  // not at every feature within h (in the fan of a many-sided lamp, a
  // thousand of them).
  const double ex = hi.x - lo.x, ey = hi.y - lo.y, extent = std::max(ex, ey);
  std::vector<double> lengths;
  lengths.reserve(features.size());
  for (const auto& f : features) lengths.push_back(length(f[1] - f[0]));
  cell = h;
  if (!lengths.empty()) {
    const auto middle = lengths.begin() + std::ptrdiff_t(lengths.size() / 2);
    std::nth_element(lengths.begin(), middle, lengths.end());
    cell = std::max({std::min(*middle, h), extent / 4096,
                     std::sqrt(ex * ey / (8.0 * double(features.size())))});
  }
  if (!(cell > 0)) cell = extent > 0 ? extent : 1;
  // Far above rounding, far below a cell: a feature that meets a segment or
  // passes at a distance to rounding of a cell (at a corner, or at its own
  // end) is listed in every cell a walk or a ring may take there.
  margin = 1e-9 * std::max(extent, cell);
  nx = int(ex / cell) + 1;
  ny = int(ey / cell) + 1;
  // Each feature goes into the cells that it passes within the margin of,
  // column by column (a long feature costs its length in cells, not its
  // bounding box's area).
  std::vector<std::pair<std::uint32_t, int>> entries;
  for (int f = 0; f < int(features.size()); ++f) {
    const Vec2 a = features[std::size_t(f)][0], b = features[std::size_t(f)][1];
    const double x0 = std::min(a.x, b.x), x1 = std::max(a.x, b.x);
    for (int ix = column(x0 - margin); ix <= column(x1 + margin); ++ix) {
      double y0 = std::min(a.y, b.y), y1 = std::max(a.y, b.y);
      if (a.x != b.x) {
        const double xa = std::max(x0, lo.x + ix * cell - margin),
                     xb = std::min(x1, lo.x + (ix + 1) * cell + margin);
        const double ta = std::clamp((xa - a.x) / (b.x - a.x), 0.0, 1.0),
                     tb = std::clamp((xb - a.x) / (b.x - a.x), 0.0, 1.0);
        const double ya = a.y + (b.y - a.y) * ta, yb = a.y + (b.y - a.y) * tb;
        y0 = std::min(ya, yb);
        y1 = std::max(ya, yb);
      }
      for (int iy = row(y0 - margin); iy <= row(y1 + margin); ++iy)
        entries.emplace_back(std::uint32_t(iy * nx + ix), f);
    }
  }
  std::sort(entries.begin(), entries.end());
  start.assign(std::size_t(nx) * ny + 1, 0);
  for (const auto& e : entries) ++start[e.first + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  cells.reserve(entries.size());
  for (const auto& e : entries) cells.push_back(e.second);
}

int ThinParts::column(double x) const {
  return std::clamp(int(std::floor((x - lo.x) / cell)), 0, nx - 1);
}
int ThinParts::row(double y) const {
  return std::clamp(int(std::floor((y - lo.y) / cell)), 0, ny - 1);
}

bool ThinParts::find(const Vec2& x, Strip* strip) const {
  if (features.empty()) return false;
  // The narrowest thin part at x is the qualifying pair of features within
  // h of x of smallest summed distance (ties: the pair of lower numbers,
  // the lower first). The features come nearest first: from rings of cells
  // around x's, each ring making every feature nearer than its inner radius
  // known; a pair is tried when its farther member comes, against the
  // nearer ones before it, and the search stops as soon as no later pair
  // can be narrower than the best found (in a fan of hundreds of curves,
  // after the few features next to x instead of all within h).
  struct Near {
    int feature;
    double distance;
  };
  thread_local std::vector<Near> pending, known;  // gathered; taken in distance order
  thread_local std::vector<std::uint32_t> seen;
  thread_local std::uint32_t stamp = 0;
  if (seen.size() < features.size()) seen.resize(features.size(), 0);
  if (++stamp == 0) {
    std::fill(seen.begin(), seen.end(), 0);
    stamp = 1;
  }
  pending.clear();
  known.clear();
  // The acute angle between two lines is under kThinAngleDegrees when the
  // cross product of their unit directions is under its sine.
  const double sin_limit = std::sin(kThinAngleDegrees * kPi / 180);
  bool found = false;
  double best_width = INFINITY;
  std::pair<int, int> best_pair{0, 0};
  // Tries the pair of i and j (the lower-numbered one as f); true when it
  // makes a thin part at x.
  const auto try_pair = [&](const Near& i, const Near& j) {
    const Near& a = i.feature < j.feature ? i : j;
    const Near& b = i.feature < j.feature ? j : i;
    const auto& f = features[std::size_t(a.feature)];
    const auto& g = features[std::size_t(b.feature)];
    Vec2 df = f[1] - f[0], dg = g[1] - g[0];
    df = df * (1 / length(df));
    dg = dg * (1 / length(dg));
    if (dot(df, dg) < 0) dg = dg * -1.0;
    if (std::abs(cross(df, dg)) >= sin_limit) return false;
    // Between the two lines, in their acute angle: on opposite sides of
    // them, with the directions pointing the same way. Two pieces of one
    // straight curve put x on the same side of both.
    const double sf = cross(df, x - f[0]), sg = cross(dg, x - g[0]);
    if (sf * sg >= 0) return false;
    if (!strip) return true;
    // The width: the distances to the two constraints (not their lines:
    // a short constraint whose line passes near x makes no strip there).
    const double width = a.distance + b.distance;
    const std::pair<int, int> pair{a.feature, b.feature};
    if (!found || width < best_width || (width == best_width && pair < best_pair)) {
      best_pair = pair;
      best_width = width;
      const Vec2 d = df + dg;  // the mean direction (the two point the same way)
      strip->width = width;
      strip->normal = Vec2(-d.y, d.x) * (1 / length(d));
      // Near an end that does not go on straight, along its feature.
      const double margin_along = kEndColumnAspect * width;
      const int fi = a.feature, gi = b.feature;
      const Vec2 uf = f[1] - f[0], ug = g[1] - g[0];
      const double lf = length(uf), lg = length(ug);
      const double tf = dot(x - f[0], uf) / lf, tg = dot(x - g[0], ug) / lg;
      strip->end = (!goes_on[2 * std::size_t(fi)] && tf < margin_along) ||
                   (!goes_on[2 * std::size_t(fi) + 1] && lf - tf < margin_along) ||
                   (!goes_on[2 * std::size_t(gi)] && tg < margin_along) ||
                   (!goes_on[2 * std::size_t(gi) + 1] && lg - tg < margin_along);
    }
    found = true;
    return true;
  };
  const int cx = column(x.x), cy = row(x.y);
  const int last_ring = std::max({cx, nx - 1 - cx, cy, ny - 1 - cy});
  for (int r = 0;; ++r) {
    // Ring r: the cells r steps from x's (clamped to the grid, which only
    // brings cells nearer).
    const auto gather = [&](int ix, int iy) {
      if (ix < 0 || ix >= nx || iy < 0 || iy >= ny) return;
      const std::size_t c = std::size_t(iy) * nx + ix;
      for (int k = start[c]; k < start[c + 1]; ++k) {
        const int gi = cells[std::size_t(k)];
        if (seen[std::size_t(gi)] == stamp) continue;
        seen[std::size_t(gi)] = stamp;
        const auto& g = features[std::size_t(gi)];
        const double d = distance_to_segment(x, g[0], g[1]);
        if (d < h) pending.push_back({gi, d});
      }
    };
    if (r == 0) {
      gather(cx, cy);
    } else {
      for (int ix = cx - r; ix <= cx + r; ++ix) {
        gather(ix, cy - r);
        gather(ix, cy + r);
      }
      for (int iy = cy - r + 1; iy <= cy + r - 1; ++iy) {
        gather(cx - r, iy);
        gather(cx + r, iy);
      }
    }
    // Every feature that passes within r cells of x is listed in a cell of
    // rings 0..r (a point that near x lies in a cell at most r steps from
    // x's), so none is still unknown nearer than that.
    const double complete = r >= last_ring ? INFINITY : r * cell - margin;
    std::sort(pending.begin(), pending.end(), [](const Near& a, const Near& b) {
      return a.distance > b.distance || (a.distance == b.distance && a.feature > b.feature);
    });
    while (!pending.empty() && pending.back().distance <= complete) {
      const Near j = pending.back();
      pending.pop_back();
      // Every pair with j or a later feature is at least j's distance wide.
      if (found && j.distance > best_width) return true;
      for (const Near& i : known) {
        if (found && i.distance + j.distance > best_width) break;
        if (try_pair(i, j) && !strip) return true;
      }
      known.push_back(j);
    }
    if (complete >= h || (found && complete >= best_width)) return found;
  }
}

template <class Visit>
void ThinParts::walk(const Vec2& q, const Vec2& e, const double* until, Visit&& visit) const {
  // Cell by cell along the segment (J. Amanatides and A. Woo, "A fast voxel
  // traversal algorithm for ray tracing", Eurographics 1987): the
  // parameters at which it leaves the current column and row.
  const double px = (q.x - lo.x) / cell, py = (q.y - lo.y) / cell;
  const double dx = e.x / cell, dy = e.y / cell;
  int ix = column(q.x), iy = row(q.y);
  const int step_x = dx > 0 ? 1 : -1, step_y = dy > 0 ? 1 : -1;
  double next_x = dx > 0 ? (ix + 1 - px) / dx : dx < 0 ? (ix - px) / dx : INFINITY;
  double next_y = dy > 0 ? (iy + 1 - py) / dy : dy < 0 ? (iy - py) / dy : INFINITY;
  const double delta_x = dx != 0 ? 1 / std::abs(dx) : INFINITY,
               delta_y = dy != 0 ? 1 / std::abs(dy) : INFINITY;
  // The margin as a parameter along the segment, with room for rounding.
  const double slack = 4 * margin / std::max(length(e), margin);
  double enter = 0;
  for (;;) {
    if (enter > *until + slack) return;
    const std::size_t c = std::size_t(iy) * nx + ix;
    for (int k = start[c]; k < start[c + 1]; ++k)
      if (!visit(cells[std::size_t(k)])) return;
    if (std::min(next_x, next_y) > 1 + slack) return;
    if (next_x < next_y) {
      enter = next_x;
      next_x += delta_x;
      ix += step_x;
      if (ix < 0 || ix >= nx) return;
    } else {
      enter = next_y;
      next_y += delta_y;
      iy += step_y;
      if (iy < 0 || iy >= ny) return;
    }
  }
}

bool ThinParts::crosses(const Vec2& a, const Vec2& b) const {
  const Vec2 d = b - a;
  bool meets = false;
  const double whole = 1;
  walk(a, d, &whole, [&](int gi) {
    const auto& g = features[std::size_t(gi)];
    const Vec2 dg = g[1] - g[0];
    // Closed segments meet: each one's ends are not strictly on one side
    // of the other's line.
    const double s0 = cross(d, g[0] - a), s1 = cross(d, g[1] - a);
    const double t0 = cross(dg, a - g[0]), t1 = cross(dg, b - g[0]);
    meets = s0 * s1 <= 0 && t0 * t1 <= 0;
    return !meets;
  });
  return meets;
}

std::vector<ThinParts::Column> ThinParts::layer_columns(
    double max_edge, double diameter, const std::function<double(const Vec2&)>& light,
    double* light_scale, double background_miss) const {
  std::vector<Column> out;
  if (features.empty() || !(diameter > 0) || !light) return out;
  // First the columns' places and, with the light, how much it departs
  // across each from linear (the largest of the deviations at five points);
  // then their layers, once the light's scale over the face is known.
  struct Place {
    Vec2 q, e;         // foot on f, the normal to the reach
    double best, w;    // fraction of the normal to g, the width
    double bend = 0;   // the light's largest departure from linear across
    int hit;
    bool after = false;   // the place before it in the list is its neighbour along this side of f
    bool graded = false;  // one of the columns graded towards an end of f
    int chain = 0;        // places along one side of one feature share it
    int layers = 0;
  };
  std::vector<Place> places;
  double scale = light_scale ? *light_scale : 0;
  int chain = 0;
  const double reach = 2 * h;  // a thin part is narrower than about 2h
  const double spacing = max_edge * kLayerColumnSpacing;
  const double sin_limit = std::sin(kThinAngleDegrees * kPi / 180);
  const double tiny = 1e-9 * diameter;
  std::vector<std::uint32_t> seen(features.size(), 0);
  std::uint32_t stamp = 0;
  for (int fi = 0; fi < int(features.size()); ++fi) {
    const Vec2 a = features[std::size_t(fi)][0], b = features[std::size_t(fi)][1];
    const double len = length(b - a);
    if (len <= tiny) continue;
    const Vec2 u = (b - a) * (1 / len), n(-u.y, u.x);
    // Columns at the centres of equal pieces of f, and towards its ends at
    // half the distance to the end each time: a strip's last column is a
    // vertex of its side's end, from which the triangulation fans out
    // across the strip up to the next column (at a corner of the shadow,
    // where the strip is widest compared with its length).
    const int columns = int(std::ceil(len / spacing));
    std::vector<std::pair<double, bool>> along;  // distance from a, graded towards an end
    for (int c = 0; c < columns; ++c) along.push_back({len * (c + 0.5) / columns, false});
    // Graded down to kGradedColumnFloor max-edge from the end (not to
    // rounding): a place nearer is a column at most half as wide as that
    // (kEndColumnAspect), across which the light is linear to far below any
    // miss a layer answers, and each place costs a search for the strip
    // (a fan of hundreds of curves converging at a lamp's corner shadow
    // made 30 halvings per curve end).
    const double graded_floor = std::max(tiny, kGradedColumnFloor * max_edge);
    for (double d = len / columns / 4; d > graded_floor && along.size() < std::size_t(columns) + 128;
         d /= 2) {
      if (!goes_on[2 * std::size_t(fi)]) along.push_back({d, true});
      if (!goes_on[2 * std::size_t(fi) + 1]) along.push_back({len - d, true});
    }
    std::sort(along.begin(), along.end());
    for (const double side : {1.0, -1.0}) {
      ++chain;
      const Vec2 e = n * (side * reach);
      bool previous = false;  // the place before along this side of f was kept
      for (const auto& [t_along, graded] : along) {
        const double to_end = std::min(goes_on[2 * std::size_t(fi)] ? INFINITY : t_along,
                                       goes_on[2 * std::size_t(fi) + 1] ? INFINITY : len - t_along);
        const Vec2 q = a + u * t_along;
        // The first feature the normal q -> q + e meets (the smallest
        // parameter t along it, in (tiny / reach, 1]; of equal ones the
        // lowest-numbered feature), walking the cells it passes through
        // from q until they start beyond the best t found.
        double best = INFINITY;
        int hit = -1;
        // Each feature once (it is listed in every cell it passes near).
        ++stamp;
        const auto test = [&](int gi) {
          if (gi == fi || seen[std::size_t(gi)] == stamp) return true;
          seen[std::size_t(gi)] = stamp;
          const Vec2 g0 = features[std::size_t(gi)][0], dg = features[std::size_t(gi)][1] - g0;
          const double denom = cross(e, dg);
          if (denom == 0) return true;
          const double t = cross(g0 - q, dg) / denom, v = cross(g0 - q, e) / denom;
          if (v < 0 || v > 1 || t > 1 || t * reach <= tiny) return true;
          if (t < best || (t == best && gi < hit)) {
            best = t;
            hit = gi;
          }
          return true;
        };
        walk(q, e, &best, test);
        const bool was = previous;
        previous = false;
        if (hit < fi) continue;  // none, or the strip is filled from the other side
        const Vec2 dg = features[std::size_t(hit)][1] - features[std::size_t(hit)][0];
        if (std::abs(cross(u, dg * (1 / length(dg)))) >= sin_limit) continue;
        const double w = best * reach;
        // Near an end no column closer to it than the strip is wide: the
        // triangles there are no longer long along the strip.
        if (to_end < kEndColumnAspect * w && to_end < 0.5 * len / columns) continue;
        Place place{q, e, best, w, 0, hit, was};
        place.graded = graded;
        place.chain = chain;
        places.push_back(place);
        previous = true;
      }
    }
  }
  // The light across a place: the bend, at five points just inside the feet
  // (a degree-0 curve has a value on each side), and its largest value.
  // In parallel over places (an exact back-projection per point; the light
  // is thread-safe); the results do not depend on the order.
  std::vector<double> largest(places.size(), 0);
  const auto sample = [&](std::size_t i) {
    Place& p = places[i];
    constexpr double kAt[5] = {1e-3, 0.25, 0.5, 0.75, 1 - 1e-3};
    double value[5];
    for (int k = 0; k < 5; ++k) {
      value[k] = light(p.q + p.e * (p.best * kAt[k]));
      largest[i] = std::max(largest[i], value[k]);
    }
    for (int k = 1; k < 4; ++k) {
      const double t = (kAt[k] - kAt[0]) / (kAt[4] - kAt[0]);
      p.bend = std::max(p.bend, std::abs(value[k] - (value[0] + (value[4] - value[0]) * t)));
    }
  };
  const auto sample_all = [&](const std::vector<std::size_t>& which) {
    tbb::parallel_for(std::size_t(0), which.size(), [&](std::size_t k) { sample(which[k]); });
    for (const std::size_t i : which) scale = std::max(scale, largest[i]);
  };
  // (w / D)^(1/4) sqrt(bend / M) layers (kStripLayerExponent).
  const auto layers_of = [&](const Place& p) {
    // M: measured, or that of a light of the scale over D.
    const double miss = background_miss > 0 ? background_miss
                                            : assumed_background_miss(scale, max_edge, diameter);
    const double wanted = miss > 0 ? std::pow(p.w / diameter, 1 - kStripLayerExponent) *
                                         std::sqrt(p.bend / miss)
                                   : 0;
    return int(std::min(double(kMaxLayers), std::ceil(wanted)));
  };
  // The columns at the centres first. Those graded towards an end only
  // where the strip gets layers next to it (they are there against the fans
  // at a layered strip's end; the light costs an exact back-projection per
  // point): the nearest centre place along the same side of f, if any.
  std::vector<std::size_t> centres, ends;
  for (std::size_t i = 0; i < places.size(); ++i)
    if (!places[i].graded) centres.push_back(i);
  sample_all(centres);
  for (Place& p : places)
    if (!p.graded) p.layers = layers_of(p);
  for (std::size_t i = 0; i < places.size(); ++i) {
    Place& p = places[i];
    if (!p.graded) continue;
    int neighbour = -1;
    for (std::size_t j = i + 1; j < places.size() && places[j].chain == p.chain; ++j)
      if (!places[j].graded) {
        neighbour = int(j);
        break;
      }
    for (std::size_t j = i; j-- > 0 && places[j].chain == p.chain;)
      if (!places[j].graded) {
        if (neighbour < 0 || i - j < std::size_t(neighbour) - i) neighbour = int(j);
        break;
      }
    if (neighbour >= 0 && places[std::size_t(neighbour)].layers < 2) continue;
    ends.push_back(i);
  }
  sample_all(ends);
  for (Place& p : places) p.layers = layers_of(p);  // all with the final scale
  if (light_scale) *light_scale = scale;
  bool made = false;  // the place before made a column
  for (const Place& p : places) {
    const bool previous_made = made;
    made = false;
    const int layers = p.layers;
    if (layers < 2) continue;
    Column col;
    col.feet = {p.q, p.q + p.e * p.best};
    for (int j = 1; j < layers; ++j) col.inner.push_back(p.q + p.e * (p.best * j / layers));
    col.strip = p.hit;
    col.gap = p.w / layers;
    col.continues = p.after && previous_made && out.back().strip == p.hit &&
                    out.back().inner.size() == col.inner.size();
    out.push_back(std::move(col));
    made = true;
  }
  return out;
}

namespace {

// ---------------------------------------------------------------------------
// The triangulation.

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

struct VertexInfo {
  int id = -1;          // creation order: deterministic keys for edge labels
  int input = -1;       // input point number, -1 for Steiner points
  int outer_edge = -1;  // outer edge the vertex lies on, -1 inside
  int out = -1;         // index in CdtMesh::vertices (+1; 0: used, not numbered yet)
  bool layer = false;   // a layer point of a thin strip (Refiner::add_layers)
  double light = -1;    // CdtInput::light there, once asked (Refiner::light_at)
};
struct FaceInfo {
  int parity = -1;  // boundary edges crossed from the infinite face, mod 2; -1 not reached
  bool in_domain = false;
  // CdtInput::light at the centroid, for the face of these three vertex ids
  // (a flip gives a face object new vertices).
  double light = -1;
  std::array<int, 3> light_of{-1, -1, -1};
};
using Vb = CGAL::Triangulation_vertex_base_with_info_2<VertexInfo, K>;
using Fb = CGAL::Constrained_triangulation_face_base_2<
    K, CGAL::Triangulation_face_base_with_info_2<FaceInfo, K>>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
// Exact_intersections_tag: crossing segments (none after the discontinuity
// mesher's snapping, but the input does not promise it) are split at exactly
// computed intersections.
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::Exact_intersections_tag>;
using Vh = Cdt::Vertex_handle;
using Fh = Cdt::Face_handle;

Vec2 position(Vh v) { return Vec2(v->point().x(), v->point().y()); }
K::Point_2 point(const Vec2& p) { return K::Point_2(p.x, p.y); }

// What an edge lies on: an outer edge, an input segment (the lowest-numbered
// one where several coincide), or both.
struct Label {
  int outer_edge = -1;
  int segment = -1;
};

class Refiner {
 public:
  Refiner(const CdtInput& in, double thin_size, RefinementStats& stats)
      : in(in), thin(in, thin_size), strips(in, in.max_edge * kStripFraction), stats(stats) {}

  CdtMesh run() {
    build();
    add_layers();
    refine();
    return output();
  }

 private:
  const CdtInput& in;
  const ThinParts thin;
  // Strips that get layers, and their ends (kStripFraction): with the light
  // only.
  const ThinParts strips;
  RefinementStats& stats;
  Cdt cdt;
  std::vector<Vh> vh;                               // per input point
  std::vector<std::vector<Vh>> chain;               // per outer edge: corner, edge points, corner
  std::unordered_map<std::uint64_t, Label> labels;  // constrained edges, by vertex ids
  int next_id = 0;
  std::size_t input_vertices = 0;
  double eps = 0;
  double max_edge_squared = 0, sine_squared = 0;
  double flat_squared = 0;  // squared altitude under which a face is flat to rounding
  Vec2 lo, hi;              // the input points' bounding box
  double diameter = 0;      // its diagonal (D in cdt.h)
  double light_scale = 0;   // the largest value of CdtInput::light seen before refinement
  // The light's miss at the centroid of linear interpolation on triangles of
  // side max_edge over the face (kStripLayerExponent's background): the
  // median over a 5 x 5 grid of them, of those wholly inside the polygon (a
  // few may straddle a penumbra; the median keeps them out), and at least
  // 1/16 of that of a light of the scale's, V max_edge^2 / (4 D^2). 0 (use
  // the latter) if fewer than 5 fit.
  double background_miss = 0;
  double measure_background_miss() const {
    const double h = in.max_edge, r = h / std::sqrt(3.0);  // circumradius
    std::vector<double> misses;
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < 5; ++j) {
        const Vec2 c(lo.x + (hi.x - lo.x) * (i + 0.5) / 5, lo.y + (hi.y - lo.y) * (j + 0.5) / 5);
        const Vec2 v[3] = {c + Vec2(0, r), c + Vec2(-h / 2, -r / 2), c + Vec2(h / 2, -r / 2)};
        bool inside = point_in_polygon(in.outer, c);
        for (const Vec2& p : v) inside = inside && point_in_polygon(in.outer, p);
        if (!inside) continue;
        misses.push_back(
            std::abs(in.light(c) - (in.light(v[0]) + in.light(v[1]) + in.light(v[2])) / 3));
      }
    if (misses.size() < 5) return 0;
    std::nth_element(misses.begin(), misses.begin() + misses.size() / 2, misses.end());
    const double least = assumed_background_miss(light_scale, h, diameter) / 16;
    return std::max(misses[misses.size() / 2], least);
  }
  // Flat to rounding: an altitude under 1e-9 of the coordinates' size.
  bool flat(const Vec2& a, const Vec2& b, const Vec2& c) const {
    const double twice_area = cross(b - a, c - a);
    const double longest2 = std::max({dot(b - a, b - a), dot(c - b, c - b), dot(a - c, a - c)});
    return twice_area * twice_area < flat_squared * longest2;
  }
  double light_at(Vh v) const {
    if (v->info().light < 0) v->info().light = in.light(position(v));
    return v->info().light;
  }

  // Bad faces, worst first (as CGAL's Delaunay_mesher_2 takes them): too
  // large before too skinny, larger before smaller, skinnier before less
  // skinny, then in the order found (the sequence number, for determinism).
  struct Queued {
    Fh f;
    std::array<Vh, 3> v;
    int kind;      // 0: too large, 1: too skinny, 2: missing the light where a strip ends
    // kind 0: minus the longest squared edge; 1: sin^2 of the smallest
    // angle; 2: minus the light's miss at the centroid over the miss allowed
    double value;
    std::uint64_t sequence;
    bool operator>(const Queued& o) const {
      return std::tie(kind, value, sequence) > std::tie(o.kind, o.value, o.sequence);
    }
  };
  std::priority_queue<Queued, std::vector<Queued>, std::greater<Queued>> queue;
  std::uint64_t sequence = 0;

  void number(Vh v) {
    if (v->info().id < 0) v->info().id = next_id++;
  }

  void build() {
    const int n = int(in.outer.size());
    PENUMBRA_CHECK_GE(n, 3);
    PENUMBRA_CHECK(in.edge_points.empty() || int(in.edge_points.size()) == n);
    PENUMBRA_CHECK(in.max_edge > 0 && std::isfinite(in.max_edge));
    PENUMBRA_CHECK(in.min_angle_degrees > 0 && in.min_angle_degrees <= 20.7);
    max_edge_squared = in.max_edge * in.max_edge;
    const double sine = std::sin(in.min_angle_degrees * kPi / 180);
    sine_squared = sine * sine;

    std::vector<Vec2> points = in.outer;
    std::vector<int> point_edge(static_cast<std::size_t>(n));
    std::iota(point_edge.begin(), point_edge.end(), 0);
    if (!in.edge_points.empty())
      for (int k = 0; k < n; ++k)
        for (const Vec2& p : in.edge_points[std::size_t(k)]) {
          points.push_back(p);
          point_edge.push_back(k);
        }
    points.insert(points.end(), in.interior_points.begin(), in.interior_points.end());
    point_edge.resize(points.size(), -1);
    double extent = 0;
    for (const Vec2& p : points) extent = std::max({extent, std::abs(p.x), std::abs(p.y)});
    eps = 1e-12 * extent;  // "on a constraint", as mesh_polygon
    // Flat: an altitude under 1e-9 of the coordinates' size, 1e7 times
    // rounding and ten times the discontinuity mesher's snap tolerance.
    flat_squared = (1e-9 * extent) * (1e-9 * extent);
    lo = Vec2(INFINITY, INFINITY);
    hi = Vec2(-INFINITY, -INFINITY);
    for (const Vec2& p : points) {
      lo = Vec2(std::min(lo.x, p.x), std::min(lo.y, p.y));
      hi = Vec2(std::max(hi.x, p.x), std::max(hi.y, p.y));
    }
    diameter = length(hi - lo);

    vh.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      vh[i] = cdt.insert(point(points[i]));
      VertexInfo& info = vh[i]->info();
      if (info.input < 0) {  // a repeated point keeps its first number
        info.input = int(i);
        info.outer_edge = point_edge[i];
      }
      number(vh[i]);
    }
    PENUMBRA_CHECK_EQ(cdt.dimension(), 2);
    // Four far corners around the input, so that the triangles outside the
    // polygon reach out to them. Without them the outside is the convex
    // hull's, whose faces along a straight boundary edge are flat to
    // rounding (boundary points off the line by an ulp), and splitting a
    // boundary edge next to one can invert it (split()).
    {
      const double margin = std::max(hi.x - lo.x, hi.y - lo.y);
      for (const Vec2& corner :
           {Vec2(lo.x - margin, lo.y - margin), Vec2(hi.x + margin, lo.y - margin),
            Vec2(hi.x + margin, hi.y + margin), Vec2(lo.x - margin, hi.y + margin)})
        number(cdt.insert(point(corner)));
    }

    chain.assign(std::size_t(n), {});
    int next = n;
    for (int k = 0; k < n; ++k) {
      chain[std::size_t(k)].push_back(vh[std::size_t(k)]);
      const int m = in.edge_points.empty() ? 0 : int(in.edge_points[std::size_t(k)].size());
      for (int j = 0; j < m; ++j) chain[std::size_t(k)].push_back(vh[std::size_t(next++)]);
      chain[std::size_t(k)].push_back(vh[std::size_t((k + 1) % n)]);
    }
    for (const auto& c : chain)
      for (std::size_t j = 0; j + 1 < c.size(); ++j)
        if (c[j] != c[j + 1]) cdt.insert_constraint(c[j], c[j + 1]);
    for (const auto& s : in.segments) {
      PENUMBRA_CHECK(s[0] >= 0 && s[0] < int(points.size()) && s[1] >= 0 &&
                     s[1] < int(points.size()));
      if (vh[std::size_t(s[0])] != vh[std::size_t(s[1])])
        cdt.insert_constraint(vh[std::size_t(s[0])], vh[std::size_t(s[1])]);
    }
    // Crossings CGAL inserted are vertices too.
    for (auto v = cdt.finite_vertices_begin(); v != cdt.finite_vertices_end(); ++v) number(v);
    input_vertices = cdt.number_of_vertices();

    // Labels, by walking each input constraint along the constrained edges.
    for (int k = 0; k < n; ++k) {
      const auto& c = chain[std::size_t(k)];
      for (std::size_t j = 0; j + 1 < c.size(); ++j)
        if (c[j] != c[j + 1])
          walk_constraint(cdt, c[j], c[j + 1], eps, [&](Vh a, Vh b) {
            labels[edge_key(a->info().id, b->info().id)].outer_edge = k;
            for (Vh v : {a, b})
              if (v->info().input < 0) v->info().outer_edge = k;
          });
    }
    for (std::size_t s = 0; s < in.segments.size(); ++s) {
      const Vh a = vh[std::size_t(in.segments[s][0])], b = vh[std::size_t(in.segments[s][1])];
      if (a != b)
        walk_constraint(cdt, a, b, eps, [&](Vh p, Vh q) {
          Label& l = labels[edge_key(p->info().id, q->info().id)];
          if (l.segment < 0) l.segment = int(s);
        });
    }

    mark_domain();
  }

  // The domain: faces reached from the infinite face across an odd number
  // of boundary edges (as mesh_polygon marks it).
  void mark_domain() {
    for (auto f = cdt.all_faces_begin(); f != cdt.all_faces_end(); ++f) f->info().parity = -1;
    std::queue<Fh> fifo;
    cdt.infinite_face()->info().parity = 0;
    fifo.push(cdt.infinite_face());
    while (!fifo.empty()) {
      const Fh f = fifo.front();
      fifo.pop();
      for (int i = 0; i < 3; ++i) {
        const Fh g = f->neighbor(i);
        if (g->info().parity >= 0) continue;
        g->info().parity = f->info().parity ^ int(on_boundary(f, i));
        fifo.push(g);
      }
    }
    for (auto f = cdt.all_faces_begin(); f != cdt.all_faces_end(); ++f)
      f->info().in_domain = !cdt.is_infinite(f) && f->info().parity == 1;
  }

  const Label* label(Fh f, int i) const {
    auto it =
        labels.find(edge_key(f->vertex(Cdt::cw(i))->info().id, f->vertex(Cdt::ccw(i))->info().id));
    return it == labels.end() ? nullptr : &it->second;
  }
  bool on_boundary(Fh f, int i) const {
    const Label* l = label(f, i);
    return l && l->outer_edge >= 0;
  }

  // Badness of an inside face: too large, or too skinny outside thin parts.
  // sin^2 of the smallest angle of the triangle p: the smallest angle is
  // opposite the shortest edge, and sin^2 of it is (2 area)^2 over the
  // product of the other two squared lengths (as CGAL's criteria compute it).
  static double smallest_sine_squared(const Vec2 p[3]) {
    double len2[3];
    for (int k = 0; k < 3; ++k) {
      const Vec2 e = p[(k + 2) % 3] - p[(k + 1) % 3];  // opposite vertex k
      len2[k] = dot(e, e);
    }
    const int s = int(std::min_element(len2, len2 + 3) - len2);
    const double twice_area = cross(p[1] - p[0], p[2] - p[0]);
    return twice_area * twice_area / (len2[(s + 1) % 3] * len2[(s + 2) % 3]);
  }

  enum class Bad { kNo, kSize, kShape, kStripEnd };
  Bad badness(Fh f) const {
    double value;
    return badness(f, value);
  }
  Bad badness(Fh f, double& value) const {
    const Vec2 p[3] = {position(f->vertex(0)), position(f->vertex(1)), position(f->vertex(2))};
    double len2[3];
    for (int k = 0; k < 3; ++k) {
      const Vec2 e = p[(k + 2) % 3] - p[(k + 1) % 3];  // opposite vertex k
      len2[k] = dot(e, e);
    }
    // The same squared lengths in doubles that the size check compares.
    if (std::max({len2[0], len2[1], len2[2]}) > max_edge_squared) {
      value = -std::max({len2[0], len2[1], len2[2]});
      return Bad::kSize;
    }
    // Flat to rounding: three points of nearly straight constraints whose
    // middle one lies off the line by rounding or by a snap (a face of the
    // convex hull of the points of a boundary edge, for instance). No point
    // inserted near it makes it better; it is thinner than any thin part.
    if (flat(p[0], p[1], p[2])) return Bad::kNo;
    const double longest2 = std::max({len2[0], len2[1], len2[2]});
    // Where a strip that gets layers (add_layers) ends (a corner of a
    // shadow, curves crossing, the tip of a small angle:
    // ThinParts::Strip::end), refined by the light in every direction
    // (kCornerMiss).
    const Vec2 centroid = (p[0] + p[1] + p[2]) * (1.0 / 3);
    ThinParts::Strip strip;
    if (in.light && strips.find(centroid, &strip) && strip.end) {
      // While linear interpolation of the light misses its value at the
      // centroid by more than kCornerMiss allows, down to the layer size.
      const double floor = in.max_edge * std::pow(strip.width / diameter, kStripLayerExponent);
      if (longest2 > floor * floor) {
        const std::array<int, 3> ids{f->vertex(0)->info().id, f->vertex(1)->info().id,
                                     f->vertex(2)->info().id};
        if (f->info().light_of != ids) {
          f->info().light = in.light(centroid);
          f->info().light_of = ids;
        }
        const double miss = std::abs(
            f->info().light -
            (light_at(f->vertex(0)) + light_at(f->vertex(1)) + light_at(f->vertex(2))) / 3);
        const double miss_elsewhere =
            background_miss > 0 ? background_miss
                                : assumed_background_miss(light_scale, in.max_edge, diameter);
        const double allowed = 4 * kCornerMiss * miss_elsewhere * diameter / strip.width;
        if (miss > allowed) {
          value = -miss / allowed;
          return Bad::kStripEnd;
        }
      }
    }
    // In a thin part: never refined for angle.
    if (thin.contains(centroid)) return Bad::kNo;
    // Next to a layer point (where a layered strip ends, or beside it) not
    // refined for angle either, or the layers' short edges would grade the
    // mesh around the strip down to their size.
    if (has_layer_point(f)) return Bad::kNo;
    const double sine2 = smallest_sine_squared(p);
    if (sine2 >= sine_squared) return Bad::kNo;
    value = sine2;
    return Bad::kShape;
  }

  // Layer points and rows keep this fraction of the gap between a column's
  // points away from other vertices and constraints.
  static constexpr double kLayerClearance = 0.25;
  static bool has_layer_point(Fh f) {
    return f->vertex(0)->info().layer || f->vertex(1)->info().layer || f->vertex(2)->info().layer;
  }

  // Layer points of thin strips (ThinParts::layer_columns), before
  // refinement: each column's feet split the constrained edges they lie on
  // (so that the column is a line of vertices from side to side, and the
  // Delaunay triangulation between two columns is layered instead of fanned
  // out from the sides' own vertices), then its inner points, those strictly
  // inside the domain and off every vertex and constraint.
  void add_layers() {
    const double on_constraint = 1e-9 * diameter;
    // Feet closer than this to a vertex of their side use that vertex.
    const double foot_gap = 0.125 * kLayerColumnSpacing * in.max_edge;
    if (in.light) {
      for (const Vh& v : vh) light_scale = std::max(light_scale, light_at(v));
      background_miss = measure_background_miss();
    }
    const std::vector<ThinParts::Column> columns =
        strips.layer_columns(in.max_edge, diameter, in.light, &light_scale, background_miss);
    std::vector<std::vector<Vh>> inner(columns.size());  // Vh() where a point was left out
    Fh hint;
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const ThinParts::Column& col = columns[c];
      for (const Vec2& x : col.feet) {
        Cdt::Locate_type lt;
        int li;
        const Fh f = cdt.locate(point(x), lt, li, hint);
        if (lt != Cdt::FACE && lt != Cdt::EDGE) continue;
        // The constrained edge of f that x lies on, to rounding; not on the
        // boundary (its points are shared with the neighbouring faces).
        int edge = -1;
        for (int i = 0; i < 3 && edge < 0; ++i) {
          if (!f->is_constrained(i) || on_boundary(f, i)) continue;
          const Vec2 a = position(f->vertex(Cdt::ccw(i))), b = position(f->vertex(Cdt::cw(i)));
          if (distance_to_segment(x, a, b) <= on_constraint &&
              std::min(length(x - a), length(x - b)) >= foot_gap)
            edge = i;
        }
        if (edge < 0) continue;
        // Not where a face of the split would be flat to rounding (a third
        // point of a nearly straight curve opposite the edge).
        bool flat_split = false;
        for (const Fh g : {f, f->neighbor(edge)}) {
          if (cdt.is_infinite(g)) continue;
          const int i = g == f ? edge : cdt.mirror_index(f, edge);
          const Vec2 a = position(g->vertex(Cdt::ccw(i))), b = position(g->vertex(Cdt::cw(i)));
          const Vec2 c = position(g->vertex(i));
          flat_split |= flat(a, x, c) || flat(x, b, c);
        }
        if (flat_split) continue;
        if (const Vh v = split_at(f, edge, x); v != Vh()) {
          v->info().layer = true;
          ++stats.layer_points;
          hint = v->face();
        }
      }
      for (const Vec2& x : col.inner) {
        inner[c].push_back(Vh());
        const K::Point_2 p = point(x);
        Cdt::Locate_type lt;
        int li;
        const Fh f = cdt.locate(p, lt, li, hint);
        if (lt != Cdt::FACE && lt != Cdt::EDGE) continue;
        if (!f->info().in_domain || (lt == Cdt::EDGE && f->is_constrained(li))) continue;
        // Not next to a vertex or a constraint (a curve ending in the strip,
        // a row or a point of a column from another strip): that would make
        // a face flat to rounding.
        const double clearance = std::max(in.min_edge_length, kLayerClearance * col.gap);
        bool near = false;
        for (const Fh g : {f, f->neighbor(0), f->neighbor(1), f->neighbor(2)}) {
          if (cdt.is_infinite(g)) continue;
          for (int k = 0; k < 3; ++k) {
            const Vec2 a = position(g->vertex(Cdt::ccw(k))), b = position(g->vertex(Cdt::cw(k)));
            near |= length(position(g->vertex(k)) - x) < clearance ||
                    (g->is_constrained(k) && distance_to_segment(x, a, b) < clearance);
          }
        }
        if (near) continue;
        const Vh v = cdt.insert(p, lt, f, li);
        number(v);
        v->info().layer = true;
        // Inside the domain and on no constraint: so is every face around it.
        Cdt::Face_circulator fc = cdt.incident_faces(v), done = fc;
        do fc->info().in_domain = true;
        while (++fc != done);
        hint = v->face();
        inner[c].back() = v;
        ++stats.layer_points;
      }
    }
    // Rows between consecutive columns of a strip, where no feature crosses
    // them (a curve crossing the strip between two columns, at a corner).
    bool any = false;
    for (std::size_t c = 1; c < columns.size(); ++c) {
      if (!columns[c].continues) continue;
      for (std::size_t j = 0; j < inner[c].size(); ++j) {
        const Vh a = inner[c - 1][j], b = inner[c][j];
        if (a == Vh() || b == Vh() || a == b || strips.crosses(position(a), position(b))) continue;
        // No vertex but its ends next to the row: it would make a face flat
        // to rounding, or split the row.
        const double clearance =
            std::max(in.min_edge_length, kLayerClearance * std::min(columns[c - 1].gap, columns[c].gap));
        bool near = false;
        Cdt::Line_face_circulator lf = cdt.line_walk(a->point(), b->point(), a->face()), first = lf;
        if (lf != nullptr) do {
            if (cdt.is_infinite(lf)) {
              near = true;
              break;
            }
            for (int k = 0; k < 3; ++k) {
              const Vh v = lf->vertex(k);
              if (v != a && v != b && distance_to_segment(position(v), position(a), position(b)) < clearance)
                near = true;
            }
            if (lf->has_vertex(b)) break;
          } while (!near && ++lf != first);
        if (near) continue;
        cdt.insert_constraint(a, b);
        ++stats.layer_rows;
        any = true;
      }
    }
    if (any) {
      // A row crossing another row (never two of one strip) made a vertex;
      // faces the rows cut were made again, unmarked.
      for (auto v = cdt.finite_vertices_begin(); v != cdt.finite_vertices_end(); ++v) number(v);
      mark_domain();
    }
  }

  void push_if_bad(Fh f) {
    if (!f->info().in_domain) return;
    double value = 0;
    const Bad bad = badness(f, value);
    if (bad != Bad::kNo)
      queue.push({f,
                  {f->vertex(0), f->vertex(1), f->vertex(2)},
                  bad == Bad::kSize ? 0 : bad == Bad::kShape ? 1 : 2,
                  value,
                  sequence++});
  }
  void push_star(Vh v) {
    Cdt::Face_circulator fc = cdt.incident_faces(v), done = fc;
    do push_if_bad(fc);
    while (++fc != done);
  }
  // The face queued is still there (a face with the same three vertices is
  // the same triangle).
  static bool alive(const Queued& q) {
    for (int k = 0; k < 3; ++k)
      if (q.f->vertex(k) != q.v[std::size_t(k)]) return false;
    return true;
  }

  // Where the straight walk from inside f towards p ends.
  struct Walk {
    enum { kReached, kBlocked, kDegenerate } result = kDegenerate;
    Fh face;        // kReached: the face containing p (closed)
    int edge = -1;  // kBlocked: the constrained edge (face, edge) in the way
  };
  Walk walk(Fh f, const K::Point_2& p) const {
    static constexpr double kWeights[4][3] = {
        {1.0 / 3, 1.0 / 3, 1.0 / 3}, {0.5, 0.25, 0.25}, {0.25, 0.5, 0.25}, {0.25, 0.25, 0.5}};
    const K::Orientation_2 orientation = cdt.geom_traits().orientation_2_object();
    for (const auto& w : kWeights) {
      const Vec2 o2 = position(f->vertex(0)) * w[0] + position(f->vertex(1)) * w[1] +
                      position(f->vertex(2)) * w[2];
      const K::Point_2 o = point(o2);
      bool inside = true;
      for (int i = 0; i < 3; ++i)
        inside &= orientation(f->vertex(Cdt::ccw(i))->point(), f->vertex(Cdt::cw(i))->point(), o) ==
                  CGAL::LEFT_TURN;
      if (!inside) continue;  // a rounded origin outside a very thin face: try another
      Walk out;
      Fh g = f;
      bool degenerate = false;
      for (std::size_t steps = 0; steps <= cdt.number_of_faces() + 1; ++steps) {
        int exit = -1;
        bool contains = true;
        for (int i = 0; i < 3; ++i) {
          const K::Point_2& a = g->vertex(Cdt::ccw(i))->point();
          const K::Point_2& b = g->vertex(Cdt::cw(i))->point();
          if (orientation(a, b, p) != CGAL::RIGHT_TURN) continue;
          contains = false;
          const CGAL::Orientation sa = orientation(o, p, a), sb = orientation(o, p, b);
          if (sa == CGAL::COLLINEAR || sb == CGAL::COLLINEAR) {
            degenerate = true;  // the line passes through a vertex
            break;
          }
          if (sa != sb) exit = i;
        }
        if (degenerate) break;
        if (contains) {
          out.result = Walk::kReached;
          out.face = g;
          return out;
        }
        if (exit < 0) {
          degenerate = true;
          break;
        }
        if (g->is_constrained(exit) || cdt.is_infinite(g->neighbor(exit))) {
          out.result = Walk::kBlocked;
          out.face = g;
          out.edge = exit;
          return out;
        }
        g = g->neighbor(exit);
      }
      if (!degenerate) break;
    }
    return {};
  }

  // Splits the constrained edge (f, i) at its midpoint, unless it is
  // shorter than the guard allows. Returns whether it did.
  bool split(Fh f, int i) {
    const Vec2 pa = position(f->vertex(Cdt::ccw(i))), pb = position(f->vertex(Cdt::cw(i)));
    if (split_at(f, i, (pa + pb) * 0.5) == Vh()) return false;
    ++stats.segment_splits;
    return true;
  }
  // Splits the constrained edge (f, i) at x (on it, to rounding), unless a
  // piece would be shorter than the guard allows. Returns the new vertex, or
  // Vh() when it refused.
  Vh split_at(Fh f, int i, const Vec2& x) {
    const Vh a = f->vertex(Cdt::ccw(i)), b = f->vertex(Cdt::cw(i));  // f is left of a -> b
    const Vec2 pa = position(a), pb = position(b);
    if (std::min(length(x - pa), length(pb - x)) < in.min_edge_length) return Vh();
    Label l;
    if (auto it = labels.find(edge_key(a->info().id, b->info().id)); it != labels.end())
      l = it->second;
    const bool left_in = f->info().in_domain, right_in = f->neighbor(i)->info().in_domain;
    // The midpoint, rounded, must leave both faces of the edge split into
    // faces of their orientation: next to a face flat to rounding it may
    // fall on the wrong side of one of them (an inverted element).
    const K::Point_2 mid = point(x);
    const K::Orientation_2 orientation = cdt.geom_traits().orientation_2_object();
    for (const Fh g : {f, f->neighbor(i)}) {
      if (cdt.is_infinite(g)) continue;
      const Vh c = g->vertex(g == f ? i : cdt.mirror_index(f, i));
      const CGAL::Orientation o = orientation(a->point(), b->point(), c->point());
      if (orientation(a->point(), mid, c->point()) != o ||
          orientation(mid, b->point(), c->point()) != o)
        return Vh();
    }
    const Vh m = cdt.insert(mid, Cdt::EDGE, f, i);
    number(m);
    m->info().outer_edge = l.outer_edge;
    labels.erase(edge_key(a->info().id, b->info().id));
    labels[edge_key(a->info().id, m->info().id)] = l;
    labels[edge_key(m->info().id, b->info().id)] = l;
    // New faces are those around m, each on one side of a -> b (flips
    // never cross the constraint).
    Cdt::Face_circulator fc = cdt.incident_faces(m), done = fc;
    do {
      if (cdt.is_infinite(fc)) {
        fc->info().in_domain = false;
        continue;
      }
      Vh u = fc->vertex(0);
      for (int k = 0; k < 3; ++k)
        if (fc->vertex(k) != m && fc->vertex(k) != a && fc->vertex(k) != b) u = fc->vertex(k);
      fc->info().in_domain =
          orientation(a->point(), b->point(), u->point()) == CGAL::LEFT_TURN ? left_in : right_in;
    } while (++fc != done);
    push_star(m);
    return m;
  }

  // Whether x lies strictly inside the diametral circle of the edge a-b.
  static bool encroaches(const Vec2& x, Vh a, Vh b) {
    return dot(position(a) - x, position(b) - x) < 0;
  }

  // One bad face: insert its refinement point, or split the constrained
  // edges that point encroaches or is hidden behind. Returns false when the
  // face is left as it is (refused).
  bool refine_face(const Queued& q, Bad bad) {
    const Fh t = q.f;
    const K::Point_2 p = cdt.circumcenter(t);
    const Vec2 pp(p.x(), p.y());
    const Walk w = walk(t, p);
    if (w.result == Walk::kDegenerate) return false;
    if (w.result == Walk::kBlocked) {
      // Hidden behind the constrained edge s: then s is encroached by p or
      // by a vertex of the face (Shewchuk 2002, lemma 1), and is split. A
      // face flat to rounding can have its circumcentre far beyond its own
      // constrained edges without either (its third vertex lies beyond the
      // edge's ends, not beside it); splitting s would not change the face,
      // and the same face would split the same place again without end.
      const Vh a = w.face->vertex(Cdt::ccw(w.edge)), b = w.face->vertex(Cdt::cw(w.edge));
      bool split_it = encroaches(pp, a, b);
      for (int k = 0; k < 3; ++k)
        if (t->vertex(k) != a && t->vertex(k) != b)
          split_it |= encroaches(position(t->vertex(k)), a, b);
      if (split_it) return split(w.face, w.edge);
      if (bad == Bad::kSize || bad == Bad::kStripEnd) {
        // The size bound must hold: split the face's longest constrained
        // edge (a face of three points of nearly straight constraints).
        int longest = -1;
        double best = 0;
        for (int i = 0; i < 3; ++i)
          if (t->is_constrained(i)) {
            const double l =
                length(position(t->vertex(Cdt::cw(i))) - position(t->vertex(Cdt::ccw(i))));
            if (l > best) {
              best = l;
              longest = i;
            }
          }
        if (longest >= 0) return split(t, longest);
      }
      return false;
    }
    // Constrained edges around the cavity that p encroaches, in a fixed order.
    zone.clear();
    boundary.clear();
    cdt.get_conflicts_and_boundary(p, std::back_inserter(zone), std::back_inserter(boundary),
                                   w.face);
    std::vector<std::pair<std::uint64_t, std::pair<Vh, Vh>>> encroached;
    auto consider = [&](Fh f, int i) {
      if (!f->is_constrained(i)) return;
      const Vh a = f->vertex(Cdt::ccw(i)), b = f->vertex(Cdt::cw(i));
      if (encroaches(pp, a, b))
        encroached.push_back({edge_key(a->info().id, b->info().id), {a, b}});
    };
    for (const Cdt::Edge& e : boundary) consider(e.first, e.second);
    for (int i = 0; i < 3; ++i) consider(w.face, i);  // p on an edge of its face
    if (!encroached.empty()) {
      std::sort(encroached.begin(), encroached.end(),
                [](const auto& x, const auto& y) { return x.first < y.first; });
      bool any = false;
      for (std::size_t j = 0; j < encroached.size(); ++j) {
        if (j > 0 && encroached[j].first == encroached[j - 1].first) continue;
        // Each split changes the triangulation: find the edge again.
        Fh f;
        int i;
        if (cdt.is_edge(encroached[j].second.first, encroached[j].second.second, f, i))
          any |= split(f, i);
      }
      return any;
    }
    // Insert p, unless it comes too near a vertex of the cavity (the guard).
    const double min_length_squared = in.min_edge_length * in.min_edge_length;
    for (const Fh& f : zone)
      for (int k = 0; k < 3; ++k) {
        const Vec2 d = position(f->vertex(k)) - pp;
        if (dot(d, d) < min_length_squared) return false;
      }
    Cdt::Locate_type lt;
    int li;
    const Fh located = cdt.locate(p, lt, li, w.face);
    if (lt == Cdt::VERTEX) return false;
    const Vh v = cdt.insert(p, lt, located, li);
    number(v);
    // The cavity lies in the face's region (it crosses no constraint), so
    // every new face is inside.
    Cdt::Face_circulator fc = cdt.incident_faces(v), done = fc;
    do fc->info().in_domain = true;
    while (++fc != done);
    ++stats.refinement_points;
    push_star(v);
    return true;
  }

  std::vector<Fh> zone;
  std::vector<Cdt::Edge> boundary;

  void refine() {
    for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) push_if_bad(f);
    const std::size_t limit =
        in.max_steiner_points == 0 ? SIZE_MAX : input_vertices + in.max_steiner_points;
    while (!queue.empty()) {
      if (cdt.number_of_vertices() >= limit) {
        stopped = true;
        return;
      }
      Queued q = queue.top();
      queue.pop();
      if (!alive(q) || !q.f->info().in_domain) continue;
      const Bad bad = badness(q.f);
      if (bad == Bad::kNo) continue;
      if (refine_face(q, bad))
        queue.push({q.f, q.v, q.kind, q.value, sequence++});  // still bad, if it survived
      else
        ++stats.refused;
    }
    PENUMBRA_DCHECK(cdt.is_valid());  // CGAL's own consistency check, debug builds only
  }

  bool stopped = false;

  CdtMesh output() {
    CdtMesh out;
    for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f)
      if (f->info().in_domain)
        for (int i = 0; i < 3; ++i) f->vertex(i)->info().out = 0;  // used
    auto add_vertex = [&](Vh v) {
      VertexInfo& info = v->info();
      if (info.out != 0) return;
      info.out = int(out.vertices.size()) + 1;
      out.vertices.push_back({position(v), info.input, info.outer_edge});
    };
    for (const Vh& v : vh) add_vertex(v);
    for (auto v = cdt.finite_vertices_begin(); v != cdt.finite_vertices_end(); ++v) add_vertex(v);
    auto out_index = [](Vh v) { return v->info().out - 1; };
    out.input_vertex.resize(vh.size());
    for (std::size_t i = 0; i < vh.size(); ++i) out.input_vertex[i] = out_index(vh[i]);

    out.min_angle_degrees = 180;
    stats.min_angle_outside_thin_parts = 180;
    for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
      if (!f->info().in_domain) continue;
      CdtTriangle t;
      for (int i = 0; i < 3; ++i) t.v[std::size_t(i)] = out_index(f->vertex(i));
      for (int k = 0; k < 3; ++k) {
        // Edge k of CdtTriangle is v[k] -> v[k+1], opposite vertex k+2.
        const int i = (k + 2) % 3;
        if (const Label* l = label(f, i)) {
          t.outer_edge[std::size_t(k)] = l->outer_edge;
          t.segment[std::size_t(k)] = l->segment;
        }
        const Vec2 e = out.vertices[std::size_t(t.v[std::size_t((k + 1) % 3)])].p -
                       out.vertices[std::size_t(t.v[std::size_t(k)])].p;
        if (dot(e, e) > max_edge_squared) out.size_bound_met = false;
      }
      const Vec2 a = out.vertices[std::size_t(t.v[0])].p, b = out.vertices[std::size_t(t.v[1])].p,
                 c = out.vertices[std::size_t(t.v[2])].p;
      const double angle = min_triangle_angle(a, b, c);
      out.min_angle_degrees = std::min(out.min_angle_degrees, angle);
      if (flat(a, b, c)) {
        ++stats.flat_triangles;
      } else {
        // Under the bound by the test refinement used (not by the angle in
        // degrees, which rounds differently).
        const Vec2 p[3] = {a, b, c};
        const bool skinny = smallest_sine_squared(p) < sine_squared;
        if (thin.contains((a + b + c) * (1.0 / 3)) || has_layer_point(f)) {
          ++stats.thin_triangles;
          stats.skinny_thin_triangles += skinny;
        } else {
          stats.min_angle_outside_thin_parts = std::min(stats.min_angle_outside_thin_parts, angle);
          stats.skinny_elsewhere += skinny;
        }
      }
      out.triangles.push_back(t);
    }
    PENUMBRA_CHECK(!out.triangles.empty());
    out.refinement_stopped = stopped;
    stats.steiner_points = cdt.number_of_vertices() - input_vertices;
    // Refinement for size always succeeds when it finishes.
    if (!stopped && stats.refused == 0) PENUMBRA_CHECK(out.size_bound_met);
    return out;
  }
};

}  // namespace

CdtMesh refine_outside_thin_parts(const CdtInput& input, RefinementStats* stats) {
  RefinementStats local;
  RefinementStats& s = stats ? *stats : local;
  s = {};
  Refiner refiner(input, input.max_edge * kThinFraction, s);
  return refiner.run();
}

}  // namespace penumbra::mesh
