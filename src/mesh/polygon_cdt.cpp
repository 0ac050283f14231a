// Constrained Delaunay refinement of one polygon (mesh_polygon, cdt.h),
// shared by the uniform and the discontinuity meshers. This is the mesh
// module's CGAL Delaunay-mesher translation unit (such units are the
// slowest of the project to compile and need the most memory), so the
// meshers around it stay CGAL-free.
//
// Refinement: CGAL's Delaunay mesher (Ruppert 1995, with Shewchuk's clusters
// at small input angles, see cdt.h) on the
// Exact_predicates_inexact_constructions_kernel; the exact-constructions
// kernel was far slower (docs/dependencies.md, "Delaunay refinement needs
// the inexact kernel").
#ifndef CGAL_NO_CDT_2_WARNING
#define CGAL_NO_CDT_2_WARNING  // debug builds: no message per constraint intersection
#endif

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Constrained_Delaunay_triangulation_face_base_2.h>
#include <CGAL/Constrained_triangulation_face_base_2.h>
#include <CGAL/Delaunay_mesh_face_base_2.h>
#include <CGAL/Delaunay_mesh_size_criteria_2.h>
#include <CGAL/Delaunay_mesher_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Mesh_2/Clusters.h>
#include <CGAL/Mesh_2/Refine_edges.h>
#include <CGAL/Mesh_2/Refine_edges_visitor.h>
#include <CGAL/Mesh_2/Refine_edges_with_clusters.h>
#include <CGAL/Mesh_2/Refine_faces.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <iterator>
#include <limits>
#include <queue>
#include <set>
#include <string>
#include <type_traits>
#include <unordered_map>
#include <utility>

#include "geometry/polygon.h"
#include "mesh/boundary_points.h"
#include "mesh/cdt.h"
#include "mesh/cdt_internal.h"
#include "mesh/mesh.h"
#include "util/check.h"
#include "util/error.h"

namespace penumbra::mesh {

using detail::edge_key;
using detail::min_triangle_angle;
using detail::walk_constraint;

// ---------------------------------------------------------------------------
// Constrained Delaunay refinement of one polygon.

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

struct VertexInfo {
  int input = -1;       // input point number, -1 for Steiner points
  int outer_edge = -1;  // outer edge the vertex lies on, -1 inside
  int out = -1;         // index in CdtMesh::vertices
};
using Vb = CGAL::Triangulation_vertex_base_with_info_2<VertexInfo, K>;
// Face info: parity of the number of boundary edges crossed from the infinite
// face, used once to mark the domain before refinement.
using FbInfo = CGAL::Triangulation_face_base_with_info_2<int, K>;
using Cfb = CGAL::Constrained_Delaunay_triangulation_face_base_2<
    K, CGAL::Constrained_triangulation_face_base_2<K, FbInfo>>;
using Fb = CGAL::Delaunay_mesh_face_base_2<K, Cfb>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
// Exact_intersections_tag: crossing segments (discontinuity mesher) are split
// at exactly computed intersections; the uniform mesher has none.
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::Exact_intersections_tag>;
// CGAL's size and shape criteria, with the size bound optionally local
// (CdtInput::size): a triangle whose longest edge is longer than the bound
// at its centroid is refined for size. Without a local bound the badness
// is CGAL's to the bit.
class Criteria : public CGAL::Delaunay_mesh_size_criteria_2<Cdt> {
  using Size = CGAL::Delaunay_mesh_size_criteria_2<Cdt>;

 public:
  Criteria(double aspect_bound, double size_bound, const std::function<double(const Vec2&)>* local)
      : Base(aspect_bound), Size(aspect_bound, size_bound), local(local) {}

  class Is_bad : public Size::Is_bad {
   public:
    Is_bad(double aspect_bound, double size_bound, const Geom_traits& traits,
           const std::function<double(const Vec2&)>* local)
        : Size::Is_bad(aspect_bound, size_bound, traits), max_size(size_bound), local(local) {}
    using Size::Is_bad::operator();
    CGAL::Mesh_2::Face_badness operator()(const Cdt::Face_handle& fh, Quality& q) const {
      if (local == nullptr) return Size::Is_bad::operator()(fh, q);
      const K::Point_2 &a = fh->vertex(0)->point(), &b = fh->vertex(1)->point(),
                       &c = fh->vertex(2)->point();
      const double bound =
          std::min(max_size, (*local)(Vec2((a.x() + b.x() + c.x()) / 3, (a.y() + b.y() + c.y()) / 3)));
      // CGAL's own badness, at the bound of this triangle.
      return Size::Is_bad(this->B, bound, this->traits)(fh, q);
    }

   private:
    double max_size;
    const std::function<double(const Vec2&)>* local;
  };
  Is_bad is_bad_object() const { return Is_bad(this->bound(), size_bound(), this->traits, local); }

 private:
  const std::function<double(const Vec2&)>* local;
};
using Mesher = CGAL::Delaunay_mesher_2<Cdt, Criteria>;

// The edge level of a refinement that never splits a constrained edge: a bad
// triangle whose refinement point would encroach one, or fall outside the
// domain or onto a constrained edge, is left as it is. CGAL 5.5's
// Mesh_2::Do_not_refine_edges (behind Delaunay_mesher_no_edge_refinement_2)
// also drops points that fall on an unconstrained edge; but the circumcentre
// of a right triangle is the midpoint of its hypotenuse, so it left pairs of
// right triangles unrefined however large (regression test: the quad of
// trial 1663). This one inserts them.
class KeepConstrainedEdges : public CGAL::Mesh_2::Refine_edges_base<Cdt> {
  using Super = CGAL::Mesh_2::Refine_edges_base<Cdt>;
  using Zone = CGAL::Triangulation_mesher_level_traits_2<Cdt>::Zone;

 public:
  explicit KeepConstrainedEdges(Cdt& tr) : Super(tr) {}
  void scan_triangulation_impl() {}  // no edge is ever queued for splitting
  CGAL::Mesher_level_conflict_status test_point_conflict_from_superior_impl(const K::Point_2& p,
                                                                            Zone& z) {
    const bool on_free_edge = z.locate_type == Cdt::EDGE && !z.fh->is_constrained(z.i);
    if ((z.locate_type != Cdt::FACE && !on_free_edge) || !z.fh->is_in_domain())
      return CGAL::CONFLICT_AND_ELEMENT_SHOULD_BE_DROPPED;
    for (const Cdt::Edge& e : z.boundary_edges)
      if (e.first->is_constrained(e.second) && !is_locally_conform(tr, e.first, e.second, p))
        return CGAL::CONFLICT_AND_ELEMENT_SHOULD_BE_DROPPED;
    return CGAL::NO_CONFLICT;
  }
};
using KeepEdgesLevel =
    CGAL::Mesh_2::Refine_edges<Cdt, CGAL::Mesh_2::Is_locally_conforming_Gabriel<Cdt>,
                               KeepConstrainedEdges>;
using KeepFacesLevel = CGAL::Mesh_2::Refine_faces<Cdt, Criteria, KeepEdgesLevel>;
using Vh = Cdt::Vertex_handle;

// Delaunay_mesher_2's own levels, for refinement with a guard.
using ClusterEdgesLevel =
    CGAL::Mesh_2::Refine_edges_with_clusters<Cdt, CGAL::Mesh_2::Is_locally_conforming_Gabriel<Cdt>>;
using ClusterFacesLevel = CGAL::Mesh_2::Refine_faces<Cdt, Criteria, ClusterEdgesLevel>;

// Trips when refinement inserts a vertex with an edge shorter than
// CdtInput::min_edge_length. Refinement that collapses towards rounding
// scale (CGAL's clusters next to angles a little over 60 degrees) ends, in
// release builds, in a segmentation fault inside CGAL (a midpoint rounded
// off its edge leaves a flat triangle: Refine_faces.h asserts in debug
// builds), so it must be stopped while edges are still far above rounding.
struct RefinementGuard {
  const Cdt& cdt;
  double min_length_squared;
  bool tripped = false;
  void check(Vh v) {
    Cdt::Vertex_circulator w = cdt.incident_vertices(v), done = w;
    if (w == nullptr) return;
    do {
      if (cdt.is_infinite(w)) continue;
      const double dx = w->point().x() - v->point().x(), dy = w->point().y() - v->point().y();
      if (dx * dx + dy * dy < min_length_squared) tripped = true;
    } while (++w != done);
  }
};

// A mesher-level visitor that does what `V` does and has the guard check
// each vertex inserted, at its level and (through previous_level) below.
template <typename V>
class Guarded {
 public:
  using Previous_visitor = Guarded<std::decay_t<decltype(std::declval<V&>().previous_level())>>;
  Guarded(const V& inner, RefinementGuard* guard) : inner(inner), guard(guard) {}
  Previous_visitor previous_level() { return Previous_visitor(inner.previous_level(), guard); }
  template <typename E, typename P>
  void before_conflicts(E e, P p) {
    inner.before_conflicts(e, p);
  }
  template <typename E, typename P, typename Z>
  void before_insertion(E e, P p, Z& z) {
    inner.before_insertion(e, p, z);
  }
  template <typename W>
  void after_insertion(W v) {
    inner.after_insertion(v);
    guard->check(v);
  }
  template <typename E, typename P, typename Z>
  void after_no_insertion(E e, P p, Z& z) {
    inner.after_no_insertion(e, p, z);
  }

 private:
  V inner;
  RefinementGuard* guard;
};

}  // namespace

int first_edge_point_number(const CdtInput& input, int edge) {
  int n = int(input.outer.size());
  for (int k = 0; k < edge && k < int(input.edge_points.size()); ++k)
    n += int(input.edge_points[k].size());
  return n;
}

std::size_t steiner_budget(const CdtInput& in, double per_square) {
  std::size_t points = in.outer.size() + in.interior_points.size();
  for (const std::vector<Vec2>& pts : in.edge_points) points += pts.size();
  const double area = std::abs(signed_area(in.outer));
  return 1000 + 100 * points + std::size_t(per_square * area / (in.max_edge * in.max_edge));
}

double longest_edge(const CdtMesh& mesh) {
  double longest = 0;
  for (const CdtTriangle& t : mesh.triangles)
    for (int k = 0; k < 3; ++k)
      longest = std::max(longest, length(mesh.vertices[std::size_t(t.v[std::size_t((k + 1) % 3)])].p -
                                         mesh.vertices[std::size_t(t.v[std::size_t(k)])].p));
  return longest;
}

CdtMesh mesh_polygon(const CdtInput& in) {
  const int n = int(in.outer.size());
  // Input points, numbered as cdt.h says.
  std::vector<Vec2> points;
  std::vector<int> point_edge;
  detail::input_points(in, points, point_edge);

  // "On a constraint": within 1e-12 of the input's size (Steiner points are
  // off theirs by rounding, 1e-16 of the coordinates).
  double extent = 0;
  for (const Vec2& p : points) extent = std::max({extent, std::abs(p.x), std::abs(p.y)});
  const double eps = 1e-12 * extent;

  Cdt cdt;
  std::vector<Vh> vh(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    vh[i] = cdt.insert(K::Point_2(points[i].x, points[i].y));
    VertexInfo& info = vh[i]->info();
    if (info.input < 0)
      info = {int(i), point_edge[i], -1};  // a repeated point keeps its first number
  }
  PENUMBRA_CHECK_EQ(cdt.dimension(), 2);

  // The boundary chain per outer edge (corner k, the points of edge k,
  // corner k+1), and the segments.
  const std::vector<std::vector<Vh>> chain = detail::insert_input_constraints(cdt, in, vh);

  // Mark the domain: a face is inside when reaching it from the infinite face
  // crosses the boundary an odd number of times. Unlike CGAL's default
  // (everything not reachable from infinity without crossing a constraint),
  // this stays right if a segment strays outside and closes off a region there.
  {
    std::set<std::pair<Vh, Vh>> boundary;
    for (const auto& c : chain)
      for (std::size_t j = 0; j + 1 < c.size(); ++j)
        if (c[j] != c[j + 1])
          walk_constraint(cdt, c[j], c[j + 1], eps, [&](Vh a, Vh b) {
            boundary.insert(a < b ? std::make_pair(a, b) : std::make_pair(b, a));
          });
    for (auto f = cdt.all_faces_begin(); f != cdt.all_faces_end(); ++f) f->info() = -1;
    std::queue<Cdt::Face_handle> queue;
    cdt.infinite_face()->info() = 0;
    queue.push(cdt.infinite_face());
    while (!queue.empty()) {
      const Cdt::Face_handle f = queue.front();
      queue.pop();
      for (int i = 0; i < 3; ++i) {
        const Cdt::Face_handle g = f->neighbor(i);
        if (g->info() >= 0) continue;
        Vh a = f->vertex(Cdt::cw(i)), b = f->vertex(Cdt::ccw(i));
        if (b < a) std::swap(a, b);
        g->info() = f->info() ^ int(boundary.count({a, b}));
        queue.push(g);
      }
    }
    for (auto f = cdt.all_faces_begin(); f != cdt.all_faces_end(); ++f)
      f->set_in_domain(!cdt.is_infinite(f) && f->info() == 1);
  }

  // Refine. CGAL's shape bound B is the squared sine of the smallest angle;
  // its size bound is on the longest edge of a triangle (squared lengths
  // compared in doubles), so it bounds every edge of every inside triangle.
  const double sine = std::sin(in.min_angle_degrees * kPi / 180);
  Criteria criteria(sine * sine, in.max_edge,
                    in.size ? &in.size : nullptr);  // Refine_faces keeps a non-const reference
  bool stopped = false;
  if (in.split_constraints && in.max_steiner_points == 0 && in.min_edge_length == 0) {
    Mesher mesher(cdt, criteria);
    mesher.init(/*domain_specified=*/true);
    mesher.refine_mesh();
  } else if (in.split_constraints) {
    // Delaunay_mesher_2's levels and visitor, assembled as it assembles them
    // (its init(true) and refine_mesh()), one point at a time, with a guard
    // on every point inserted (RefinementGuard).
    CGAL::Null_mesher_level null_level;
    CGAL::Null_mesh_visitor null_visitor;
    CGAL::Mesh_2::Clusters<Cdt> clusters(cdt);
    ClusterEdgesLevel edges(cdt, clusters, null_level);
    ClusterFacesLevel faces(cdt, criteria, edges);
    CGAL::Mesh_2::Refine_edges_visitor_from_faces<ClusterFacesLevel> visitor(faces, edges,
                                                                             null_visitor);
    clusters.create_clusters();
    edges.scan_triangulation();
    faces.scan_triangulation();
    RefinementGuard guard{cdt, in.min_edge_length * in.min_edge_length};
    const std::size_t limit = in.max_steiner_points == 0
                                  ? std::numeric_limits<std::size_t>::max()
                                  : cdt.number_of_vertices() + in.max_steiner_points;
    while (faces.try_to_insert_one_point(Guarded<decltype(visitor)>(visitor, &guard)))
      if (guard.tripped || cdt.number_of_vertices() >= limit) {
        stopped = true;
        break;
      }
  } else {
    // Assembled as CGAL's Delaunay_mesher_no_edge_refinement_2 assembles its
    // levels, with the edge level above; the domain is marked already.
    CGAL::Null_mesher_level null_level;
    CGAL::Null_mesh_visitor null_visitor;
    KeepEdgesLevel edges(cdt, null_level);
    KeepFacesLevel faces(cdt, criteria, edges);
    edges.scan_triangulation();
    faces.scan_triangulation();
    faces.refine(null_visitor);
  }

  // Output vertices: input points first, then Steiner points in CGAL's
  // (deterministic) vertex order; only vertices of inside triangles.
  CdtMesh out;
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f)
    if (f->is_in_domain())
      for (int i = 0; i < 3; ++i) f->vertex(i)->info().out = 0;  // used
  auto add_vertex = [&](Vh v) {
    VertexInfo& info = v->info();
    if (info.out != 0) return;                // unused, or numbered already
    info.out = int(out.vertices.size()) + 1;  // +1: 0 means "used, not numbered yet"
    out.vertices.push_back({Vec2(v->point().x(), v->point().y()), info.input, info.outer_edge});
  };
  for (const Vh& v : vh) add_vertex(v);
  for (auto v = cdt.finite_vertices_begin(); v != cdt.finite_vertices_end(); ++v) add_vertex(v);
  auto out_index = [](Vh v) { return v->info().out - 1; };

  // Which edges lie on which input line: walk the refined constraints.
  std::unordered_map<std::uint64_t, int> edge_outer, edge_segment;
  for (int k = 0; k < n; ++k)
    for (std::size_t j = 0; j + 1 < chain[k].size(); ++j)
      if (chain[k][j] != chain[k][j + 1])
        walk_constraint(cdt, chain[k][j], chain[k][j + 1], eps, [&](Vh a, Vh b) {
          edge_outer[edge_key(out_index(a), out_index(b))] = k;
          for (Vh v : {a, b})
            if (v->info().input < 0) out.vertices[out_index(v)].outer_edge = k;
        });
  for (std::size_t s = 0; s < in.segments.size(); ++s) {
    const Vh a = vh[in.segments[s][0]], b = vh[in.segments[s][1]];
    if (a != b)
      walk_constraint(cdt, a, b, eps, [&](Vh p, Vh q) {
        // Where segments coincide to eps, the lowest-numbered one labels.
        edge_segment.emplace(edge_key(out_index(p), out_index(q)), int(s));
      });
  }

  out.input_vertex.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) out.input_vertex[i] = out_index(vh[i]);

  out.min_angle_degrees = 180;
  const double max_edge_squared = in.max_edge * in.max_edge;
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    if (!f->is_in_domain()) continue;
    CdtTriangle t;
    for (int i = 0; i < 3; ++i) t.v[i] = out_index(f->vertex(i));
    for (int k = 0; k < 3; ++k) {
      const int a = t.v[k], b = t.v[(k + 1) % 3];
      const std::uint64_t key = edge_key(a, b);
      if (auto it = edge_outer.find(key); it != edge_outer.end()) t.outer_edge[k] = it->second;
      if (auto it = edge_segment.find(key); it != edge_segment.end()) t.segment[k] = it->second;
      // The same squared length in doubles that CGAL's size criterion compared.
      const Vec2 e = out.vertices[b].p - out.vertices[a].p;
      if (e.x * e.x + e.y * e.y > max_edge_squared) out.size_bound_met = false;
    }
    out.min_angle_degrees = std::min(
        out.min_angle_degrees,
        min_triangle_angle(out.vertices[t.v[0]].p, out.vertices[t.v[1]].p, out.vertices[t.v[2]].p));
    out.triangles.push_back(t);
  }
  PENUMBRA_CHECK(!out.triangles.empty());
  // Ruppert's refinement meets the size bound always (when it finishes).
  out.refinement_stopped = stopped;
  if (in.split_constraints && !stopped) PENUMBRA_CHECK(out.size_bound_met);
  return out;
}

}  // namespace penumbra::mesh
