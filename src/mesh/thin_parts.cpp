// Thin parts of a constrained domain (thin_parts.h, ThinParts): where two
// constraints pass close together at a small angle, the search for the
// narrowest one at a point, and the columns of layer points across thin
// strips. Delaunay refinement (cdt.cpp, refine_outside_thin_parts) leaves
// them unrefined for angle.

#include "mesh/thin_parts.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <iterator>
#include <map>
#include <numeric>
#include <utility>
#include <vector>

#include "geometry/polygon.h"
#include "util/check.h"

namespace penumbra::mesh {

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
      const auto [y0, y1] = segment_y_range(a, b, lo.x + ix * cell - margin, lo.x + (ix + 1) * cell + margin);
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
  // Gathered, as a heap whose front is the nearest (of equal distances the
  // lowest-numbered: features are listed once, so the order is total); taken
  // in that order.
  thread_local std::vector<Near> pending, known;
  const auto later = [](const Near& a, const Near& b) {
    return a.distance > b.distance || (a.distance == b.distance && a.feature > b.feature);
  };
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
        if (d < h) {
          pending.push_back({gi, d});
          std::push_heap(pending.begin(), pending.end(), later);
        }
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
    while (!pending.empty() && pending.front().distance <= complete) {
      std::pop_heap(pending.begin(), pending.end(), later);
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
    double* light_scale, double background_miss,
    const std::function<void(const Vec2*, std::size_t, double*)>& light_samples) const {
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
    Vec2 at[5];
    for (int k = 0; k < 5; ++k) at[k] = p.q + p.e * (p.best * kAt[k]);
    if (light_samples) {
      light_samples(at, 5, value);
    } else {
      for (int k = 0; k < 5; ++k) value[k] = light(at[k]);
    }
    for (int k = 0; k < 5; ++k) largest[i] = std::max(largest[i], value[k]);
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

}  // namespace penumbra::mesh
