// The layer points of thin strips (cdt.h, kStripLayerExponent;
// ThinParts::layer_columns) that Refiner (refiner_internal.h) inserts before
// refinement, and the light's miss over the rest of the face they are sized by.

#include <algorithm>
#include <cmath>
#include <cstdint>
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
#include "mesh/refiner_internal.h"
#include "util/check.h"

namespace penumbra::mesh::detail {

double Refiner::measure_background_miss() const {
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

void Refiner::add_layers() {
  const double on_constraint = 1e-9 * diameter;
  // Feet closer than this to a vertex of their side use that vertex.
  const double foot_gap = 0.125 * kLayerColumnSpacing * in.max_edge;
  if (in.light) {
    for (const Vh& v : vh) light_scale = std::max(light_scale, light_at(v));
    background_miss = measure_background_miss();
  }
  const std::vector<ThinParts::Column> columns =
      strips.layer_columns(in.max_edge, diameter, in.light, &light_scale, background_miss,
                           in.light_samples);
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

}  // namespace penumbra::mesh::detail
