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
// (the exact one is far slower here: docs/dependencies.md, "Delaunay
// refinement needs the inexact kernel"); the
// refinement loop is ours, because CGAL's Delaunay_mesher_2 cannot be told
// where not to refine.
//
// Why not CGAL's Delaunay_mesher_2 (mesh_polygon in polygon_cdt.cpp) for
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
// docs/PERFORMANCE.md, "Critical curves and discontinuity meshing", has the
// numbers (a floor under 1,980 turned boxes, before and now).
//
// Thin parts (ThinParts, thin_parts.h). With h = max_edge * kThinFraction, a point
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

void Refiner::build() {
  std::vector<Vec2> points;
  std::vector<int> point_edge;
  input_points(in, points, point_edge);
  max_edge_squared = in.max_edge * in.max_edge;
  const double sine = std::sin(in.min_angle_degrees * kPi / 180);
  sine_squared = sine * sine;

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

  chain = insert_input_constraints(cdt, in, vh);
  // Crossings CGAL inserted are vertices too.
  for (auto v = cdt.finite_vertices_begin(); v != cdt.finite_vertices_end(); ++v) number(v);
  input_vertices = cdt.number_of_vertices();

  // Labels, by walking each input constraint along the constrained edges.
  const int n = int(in.outer.size());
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

void Refiner::mark_domain() {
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

CdtMesh Refiner::output() {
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

}  // namespace penumbra::mesh::detail

namespace penumbra::mesh {

CdtMesh refine_outside_thin_parts(const CdtInput& input, RefinementStats* stats) {
  RefinementStats local;
  RefinementStats& s = stats ? *stats : local;
  s = {};
  detail::Refiner refiner(input, input.max_edge * kThinFraction, s);
  return refiner.run();
}

}  // namespace penumbra::mesh
