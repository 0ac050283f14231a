// Refiner's refinement loop (refiner_internal.h; the algorithm and why it
// ends: cdt.cpp): the queue of bad faces, the walk to a refinement point,
// the split of constrained edges it encroaches or is hidden behind, and the
// guard that refuses a refinement.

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

Refiner::Bad Refiner::badness(Fh f, double& value) const {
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

void Refiner::push_if_bad(Fh f) {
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

void Refiner::push_star(Vh v) {
  Cdt::Face_circulator fc = cdt.incident_faces(v), done = fc;
  do push_if_bad(fc);
  while (++fc != done);
}

Refiner::Walk Refiner::walk(Fh f, const K::Point_2& p) const {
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

bool Refiner::split(Fh f, int i) {
  const Vec2 pa = position(f->vertex(Cdt::ccw(i))), pb = position(f->vertex(Cdt::cw(i)));
  if (split_at(f, i, (pa + pb) * 0.5) == Vh()) return false;
  ++stats.segment_splits;
  return true;
}

Vh Refiner::split_at(Fh f, int i, const Vec2& x) {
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

bool Refiner::refine_face(const Queued& q, Bad bad) {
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

void Refiner::refine() {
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

}  // namespace penumbra::mesh::detail
