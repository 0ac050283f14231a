// The uniform mesher and the constrained Delaunay refinement it shares with
// the discontinuity mesher (cdt.h). This is the mesh module's only CGAL
// translation unit (each one costs 10-22 s and over 1 GB to compile).
//
// Refinement: CGAL's Delaunay mesher (Ruppert 1995, with Shewchuk's clusters
// at small input angles, see cdt.h) on the
// Exact_predicates_inexact_constructions_kernel; the exact-constructions
// kernel was about 1,000 times slower (docs/dependencies.md).
//
// Conformity between the faces of one object: a point on a boundary edge that
// another face of the object shares must be a vertex of both meshes, at the
// same world position to the bit. Four steps give that:
//  1. Breakpoints: each edge is cut at the corners of the object's other faces
//     that lie on it (T-junctions), so two faces sharing part of an edge see
//     that part as pieces with the same world end points.
//  2. Each piece is split into ceil(length / (max_edge / sqrt(2))) equal parts
//     by one function of its end points taken in lexicographic order, so both
//     faces compute bit-identical points. At that length, refinement for size
//     never splits a boundary edge (kPieceLength).
//  3. Refinement for angle still splits boundary edges where the polygon has
//     features smaller than max_edge (narrow strips, reflex corners). Each such
//     point is projected onto its world edge and given, as that exact world
//     point, to its own face and to every face of the object whose boundary it
//     lies on; the faces that gained points are meshed again, until none gains
//     any.
//  4. A face still gaining points after kSplittingRounds rounds (small input
//     angles: Shewchuk's clusters in one face start new ones in its
//     neighbours, without end) is meshed without splitting its boundary
//     (CdtInput::split_constraints false), which ends the rounds; its
//     triangles next to the boundary may then be skinnier than 20 degrees,
//     never larger than max_edge (kPieceLength; should one be, its boundary
//     pieces are halved, canonically as in step 2, with the same pieces of
//     its neighbours).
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
using Criteria = CGAL::Delaunay_mesh_size_criteria_2<Cdt>;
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

namespace {

// Corners of a face sharper than this are meshed by refine_outside_thin_parts
// (UniformMesher::mesh_face).
constexpr double kSliverCornerDegrees = 1;

// The smallest interior angle of a simple polygon's corners (counter-
// clockwise or not), in degrees.
double smallest_corner_degrees(const std::vector<Vec2>& poly) {
  const double orientation = signed_area(poly) >= 0 ? 1 : -1;
  double smallest = 360;
  const std::size_t n = poly.size();
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2 a = poly[(k + n - 1) % n] - poly[k], b = poly[(k + 1) % n] - poly[k];
    double angle = std::atan2(orientation * (b.x * a.y - b.y * a.x), dot(a, b)) * 180 / kPi;
    if (angle < 0) angle += 360;
    smallest = std::min(smallest, angle);
  }
  return smallest;
}

}  // namespace

int first_edge_point_number(const CdtInput& input, int edge) {
  int n = int(input.outer.size());
  for (int k = 0; k < edge && k < int(input.edge_points.size()); ++k)
    n += int(input.edge_points[k].size());
  return n;
}

CdtMesh mesh_polygon(const CdtInput& in) {
  const int n = int(in.outer.size());
  PENUMBRA_CHECK_GE(n, 3);
  PENUMBRA_CHECK(in.edge_points.empty() || int(in.edge_points.size()) == n);
  PENUMBRA_CHECK(in.max_edge > 0 && std::isfinite(in.max_edge));
  PENUMBRA_CHECK(in.min_angle_degrees > 0 && in.min_angle_degrees <= 20.7);

  // Input points, numbered as cdt.h says.
  std::vector<Vec2> points = in.outer;
  std::vector<int> point_edge(n);
  for (int k = 0; k < n; ++k) point_edge[k] = k;
  if (!in.edge_points.empty())
    for (int k = 0; k < n; ++k)
      for (const Vec2& p : in.edge_points[k]) {
        points.push_back(p);
        point_edge.push_back(k);
      }
  points.insert(points.end(), in.interior_points.begin(), in.interior_points.end());
  point_edge.resize(points.size(), -1);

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

  // The boundary chain: corner k, the points of edge k, corner k+1.
  std::vector<std::vector<Vh>> chain(n);
  {
    int next = n;
    for (int k = 0; k < n; ++k) {
      chain[k].push_back(vh[k]);
      const int m = in.edge_points.empty() ? 0 : int(in.edge_points[k].size());
      for (int j = 0; j < m; ++j) chain[k].push_back(vh[next++]);
      chain[k].push_back(vh[(k + 1) % n]);
    }
  }
  for (const auto& c : chain)
    for (std::size_t j = 0; j + 1 < c.size(); ++j)
      if (c[j] != c[j + 1]) cdt.insert_constraint(c[j], c[j + 1]);
  for (const auto& s : in.segments) {
    PENUMBRA_CHECK(s[0] >= 0 && s[0] < int(points.size()) && s[1] >= 0 &&
                   s[1] < int(points.size()));
    if (vh[s[0]] != vh[s[1]]) cdt.insert_constraint(vh[s[0]], vh[s[1]]);
  }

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
  Criteria criteria(sine * sine, in.max_edge);  // Refine_faces keeps a non-const reference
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

// ---------------------------------------------------------------------------
// The uniform mesher.

namespace {

// Rounds with Ruppert's boundary splitting (step 3), and all rounds (step 4
// and halving). The cube and L-prism tests settle in one round, the comb
// prism in up to four with splitting (with three, its last two faces keep
// their boundary in the fourth, at the same 20.3-degree minimum). Around a
// 4-degree cone apex the splits never settle, and after about 30 rounds
// pieces got small enough for CGAL's own assertion (n == zone.fh,
// Refine_edges.h: a rounded midpoint outside both faces of its edge) to fail.
constexpr int kSplittingRounds = 3;
constexpr int kMaxRounds = 8;

// Boundary pieces are at most max_edge / sqrt(2) long, so that refinement for
// size never splits them. A refinement point p that encroaches a piece ab of
// length s (or falls outside the domain beyond it, Ruppert's lemma) sees ab at
// 90 degrees or more, so min(|pa|, |pb|) <= s / sqrt(2); p is the
// circumcentre of the bad triangle being refined, whose empty circle cannot
// hold a or b, so its circumradius R <= s / sqrt(2) and its longest edge
// <= 2R <= sqrt(2) s <= max_edge: the triangle was too skinny, not too large.
// That keeps the rounds of step 3 few (with pieces of max_edge, cube faces
// took up to 10 rounds to agree and ended with more boundary points than this
// gives in one), and makes meshing without boundary splitting (step 4) safe
// for the size bound (20,000 random star polygons met it; a face missing it
// is still caught, by CdtMesh::size_bound_met).
constexpr double kPieceLength = 0.70710678118654752;  // 1 / sqrt(2), in units of max_edge

bool lexicographic_less(const Vec3& a, const Vec3& b) {
  if (a.x != b.x) return a.x < b.x;
  if (a.y != b.y) return a.y < b.y;
  return a.z < b.z;
}

// The i-th of the n-1 points splitting the piece between a and b into n equal
// parts, from the piece's end points in lexicographic order. Out of line so
// that every caller runs the same instructions (no contraction into an FMA in
// one inlined copy and not in another): both faces of a shared piece must get
// the same bits.
[[gnu::noinline]] Vec3 split_point(Vec3 a, Vec3 b, int i, int n) {
  if (lexicographic_less(b, a)) std::swap(a, b);
  return a + (b - a) * (double(i) / double(n));
}

// Parameter of the projection of p on the line a->b (0 at a, 1 at b).
double edge_parameter(const Vec3& p, const Vec3& a, const Vec3& b) {
  return dot(p - a, b - a) / length_squared(b - a);
}

double distance_to_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const double t = std::clamp(edge_parameter(p, a, b), 0.0, 1.0);
  return length(p - (a + (b - a) * t));
}

struct EdgePoint {
  Vec3 world;
  double t;  // along the edge, for ordering
};

struct FaceState {
  std::vector<std::vector<EdgePoint>> edge_points;  // per edge, ordered by t
  std::vector<int> neighbors;  // faces of the same object whose boxes touch this one's
  CdtMesh cdt;
  bool dirty = true;           // gained points since it was last meshed
  bool boundary_kept = false;  // last meshed without boundary splitting (step 4)
};

class UniformMesher {
 public:
  UniformMesher(const scene::Scene& scene, double max_edge)
      : scene(scene), max_edge(max_edge), tol(1e-9 * scene.diameter()), state(scene.faces.size()) {}

  UniformMeshStats stats;

  // Steps 1 and 2 of the file comment, for every face.
  void split_boundaries() {
    find_neighbors();
    for (std::size_t f = 0; f < state.size(); ++f) split_edges(int(f));
  }

  // The boundary points after split_boundaries(): per face, per edge, in order.
  std::vector<std::vector<std::vector<Vec3>>> boundary_points() const {
    std::vector<std::vector<std::vector<Vec3>>> out(state.size());
    for (std::size_t f = 0; f < state.size(); ++f)
      for (const auto& pts : state[f].edge_points) {
        out[f].emplace_back();
        for (const EdgePoint& e : pts) out[f].back().push_back(e.world);
      }
    return out;
  }

  Mesh run() {
    split_boundaries();
    for (int round = 0;; ++round) {
      std::vector<int> dirty;
      for (std::size_t f = 0; f < state.size(); ++f)
        if (state[f].dirty) dirty.push_back(int(f));
      if (dirty.empty()) break;
      // After kSplittingRounds no round adds points but by halving, which
      // converges; not settling is a bug, or geometry this was not made for.
      PENUMBRA_CHECK_LT(round, kMaxRounds);
      stats.rounds = round + 1;
      const bool split_boundary = round < kSplittingRounds;
      tbb::parallel_for(std::size_t(0), dirty.size(), [&](std::size_t i) {
        FaceState& s = state[dirty[i]];
        s.cdt = mesh_face(dirty[i], split_boundary);
        s.dirty = false;
        s.boundary_kept = !split_boundary;
      });
      // Sequential and in face order, so the points added do not depend on
      // thread scheduling.
      for (int f : dirty) {
        share_steiner_points(f);
        if (!state[f].cdt.size_bound_met) {
          ++stats.halved_faces;
          halve_boundary(f);
        }
      }
    }
    for (const FaceState& s : state) stats.faces_with_boundary_kept += s.boundary_kept;
    return assemble();
  }

 private:
  const scene::Scene& scene;
  const double max_edge;
  const double tol;  // "on an edge" and "the same point", in metres
  std::vector<FaceState> state;

  const Vec3& corner(int f, int k) const {
    const auto& v = scene.faces[f].vertices;
    return v[(k + v.size()) % v.size()];
  }

  // Faces of the same object whose bounding boxes, grown by tol, overlap: a
  // sweep along x per object.
  void find_neighbors() {
    std::vector<int> order;
    for (std::size_t f = 0; f < scene.faces.size(); ++f) {
      if (scene.faces[f].object >= 0) order.push_back(int(f));
      state[f].edge_points.resize(scene.faces[f].vertices.size());
    }
    std::vector<Bounds3> box(scene.faces.size());
    for (int f : order) box[f] = polygon_bounds(scene.faces[f].vertices);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      const int oa = scene.faces[a].object, ob = scene.faces[b].object;
      if (oa != ob) return oa < ob;
      if (box[a].lo.x != box[b].lo.x) return box[a].lo.x < box[b].lo.x;
      return a < b;
    });
    for (std::size_t i = 0; i < order.size(); ++i) {
      const int f = order[i];
      Bounds3 grown = box[f];
      grown.extend(box[f].lo - Vec3(tol, tol, tol));
      grown.extend(box[f].hi + Vec3(tol, tol, tol));
      for (std::size_t j = i + 1; j < order.size(); ++j) {
        const int g = order[j];
        if (scene.faces[g].object != scene.faces[f].object || box[g].lo.x > grown.hi.x) break;
        if (grown.overlaps(box[g])) {
          state[f].neighbors.push_back(g);
          state[g].neighbors.push_back(f);
        }
      }
    }
    for (FaceState& s : state) std::sort(s.neighbors.begin(), s.neighbors.end());
  }

  // True if p lies on edge k of face f, within tol, away from its corners.
  bool on_edge(const Vec3& p, int f, int k) const {
    const Vec3 &a = corner(f, k), &b = corner(f, k + 1);
    return distance_to_segment(p, a, b) <= tol && length(p - a) > tol && length(p - b) > tol;
  }

  // Adds p to edge k of face f unless a point within tol is there already.
  // Returns whether it was added.
  bool add_point(int f, int k, const Vec3& p) {
    std::vector<EdgePoint>& pts = state[f].edge_points[k];
    const Vec3 &a = corner(f, k), &b = corner(f, k + 1);
    if (length(p - a) <= tol || length(p - b) <= tol) return false;
    const double t = edge_parameter(p, a, b);
    auto it = std::lower_bound(pts.begin(), pts.end(), t,
                               [](const EdgePoint& e, double x) { return e.t < x; });
    // Points on the edge are more than tol apart, so only the two neighbours
    // in t can be within tol of p.
    if (it != pts.end() && length(it->world - p) <= tol) return false;
    if (it != pts.begin() && length(std::prev(it)->world - p) <= tol) return false;
    pts.insert(it, {p, t});
    state[f].dirty = true;
    return true;
  }

  // Adds p, a point on edge k of face f, to every edge of a neighbour it lies
  // on, and to f's edge k if it went to any (a point on an edge that no other
  // face shares stays a Steiner point unless `always`).
  void add_shared_point(int f, int k, const Vec3& p, bool always) {
    bool shared = false;
    for (int g : state[f].neighbors)
      for (std::size_t j = 0; j < scene.faces[g].vertices.size(); ++j)
        if (on_edge(p, g, int(j))) {
          add_point(g, int(j), p);
          shared = true;
        }
    if ((shared || always) && add_point(f, k, p) && shared) ++stats.shared_points;
  }

  // The points of edge k of face f from corner to corner.
  std::vector<Vec3> edge_chain(int f, int k) const {
    std::vector<Vec3> chain{corner(f, k)};
    for (const EdgePoint& e : state[f].edge_points[k]) chain.push_back(e.world);
    chain.push_back(corner(f, k + 1));
    return chain;
  }

  // Steps 1 and 2 of the file comment.
  void split_edges(int f) {
    const int n = int(scene.faces[f].vertices.size());
    for (int g : state[f].neighbors)
      for (const Vec3& c : scene.faces[g].vertices)
        for (int k = 0; k < n; ++k)
          if (on_edge(c, f, k)) add_point(f, k, c);
    for (int k = 0; k < n; ++k) {
      const std::vector<Vec3> breaks = edge_chain(f, k);
      for (std::size_t j = 0; j + 1 < breaks.size(); ++j) {
        const double len = length(breaks[j + 1] - breaks[j]);
        const int pieces = std::max(1, int(std::ceil(len / (kPieceLength * max_edge))));
        for (int i = 1; i < pieces; ++i)
          add_point(f, k, split_point(breaks[j], breaks[j + 1], i, pieces));
      }
    }
  }

  // Halving (step 4 of the file comment). The faces sharing a piece hold the
  // same points along it, so they compute the same midpoints.
  void halve_boundary(int f) {
    for (int k = 0; k < int(scene.faces[f].vertices.size()); ++k) {
      const std::vector<Vec3> chain = edge_chain(f, k);
      for (std::size_t j = 0; j + 1 < chain.size(); ++j)
        add_shared_point(f, k, split_point(chain[j], chain[j + 1], 1, 2), /*always=*/true);
    }
  }

  CdtMesh mesh_face(int f, bool split_boundary) const {
    const scene::Face& face = scene.faces[f];
    CdtInput in;
    in.outer = face.local;
    in.edge_points.resize(face.vertices.size());
    for (std::size_t k = 0; k < face.vertices.size(); ++k)
      for (const EdgePoint& e : state[f].edge_points[k])
        in.edge_points[k].push_back(face.frame.to_local(e.world));
    in.max_edge = max_edge;
    in.min_angle_degrees = 20;
    in.split_constraints = split_boundary;
    // A face with a corner sharper than kSliverCornerDegrees (a sliver):
    // CGAL's refinement crowds points into the tip, ever closer to rounding
    // (a 0.8 m triangle 1e-4 m high took 14,836 elements and 41 s, 1e-5 ran
    // out of memory, 2.7e-9 crashed inside CGAL). refine_outside_thin_parts
    // leaves the tip, a thin part, unrefined for angle and refines it for
    // size only, as the discontinuity mesher does for thin strips.
    if (smallest_corner_degrees(face.local) < kSliverCornerDegrees) return refine_outside_thin_parts(in);
    return mesh_polygon(in);
  }

  // World position of a Steiner point on edge k of face f: its frame position
  // projected onto the world edge, so that the point handed to the
  // neighbours lies on the edge they share.
  Vec3 boundary_steiner_world(int f, int k, const Vec2& local) const {
    return boundary_point_world(scene.faces[f], k, local);
  }

  // Step 3 of the file comment, for the boundary Steiner points of face f's
  // last mesh.
  void share_steiner_points(int f) {
    for (const CdtVertex& v : state[f].cdt.vertices)
      if (v.input < 0 && v.outer_edge >= 0)
        add_shared_point(f, v.outer_edge, boundary_steiner_world(f, v.outer_edge, v.p),
                         /*always=*/false);
  }

  Mesh assemble() const {
    Mesh mesh;
    for (std::size_t f = 0; f < state.size(); ++f) {
      const scene::Face& face = scene.faces[f];
      const CdtMesh& cdt = state[f].cdt;
      const int n = int(face.vertices.size());
      std::vector<Vec3> edge_world;  // input points n.. in cdt numbering
      for (const auto& pts : state[f].edge_points)
        for (const EdgePoint& e : pts) edge_world.push_back(e.world);
      const int base = int(mesh.vertices.size());
      for (const CdtVertex& v : cdt.vertices) {
        // Input points take the world position given, identical in every face
        // that shares it; Steiner points on the boundary (on edges no other
        // face shares) lie on the world edge; inside, the frame's position.
        Vec3 p;
        if (v.input >= 0 && v.input < n)
          p = face.vertices[v.input];
        else if (v.input >= n)
          p = edge_world[v.input - n];
        else if (v.outer_edge >= 0)
          p = boundary_steiner_world(int(f), v.outer_edge, v.p);
        else
          p = face.frame.to_world(v.p);
        mesh.vertices.push_back({p, v.p, int(f)});
      }
      for (const CdtTriangle& t : cdt.triangles) {
        Element e;
        e.face = int(f);
        for (int k = 0; k < 3; ++k) {
          e.v[k] = base + t.v[k];
          e.edge_degree[k] = t.outer_edge[k] >= 0 ? kBoundary : kNoCurve;
        }
        mesh.elements.push_back(e);
      }
    }
    finish_mesh(mesh, scene.faces.size());
    return mesh;
  }
};

}  // namespace

Vec3 boundary_point_world(const scene::Face& face, int edge, const Vec2& local) {
  const std::size_t n = face.vertices.size();
  const Vec3 &a = face.vertices[std::size_t(edge) % n],
             &b = face.vertices[std::size_t(edge + 1) % n];
  const Vec3 p = face.frame.to_world(local);
  return a + (b - a) * std::clamp(edge_parameter(p, a, b), 0.0, 1.0);
}

std::vector<std::vector<std::vector<Vec3>>> shared_boundary_points(const scene::Scene& scene,
                                                                   double max_edge) {
  UniformMesher mesher(scene, max_edge);
  mesher.split_boundaries();
  return mesher.boundary_points();
}

Mesh uniform_mesh(const scene::Scene& scene, double max_edge, UniformMeshStats* stats) {
  if (!(max_edge > 0) || !std::isfinite(max_edge))
    throw InputError("--max-edge",
                     "the maximum element edge must be a positive number of metres, not " +
                         std::to_string(max_edge));
  for (const scene::Face& face : scene.faces) {
    PENUMBRA_CHECK_GE(face.vertices.size(), 3u);
    PENUMBRA_CHECK_EQ(face.local.size(), face.vertices.size());  // finish_face was called
  }
  UniformMesher mesher(scene, max_edge);
  Mesh mesh = mesher.run();
  if (stats) *stats = mesher.stats;
  return mesh;
}

Mesh uniform_mesh(const scene::Scene& scene, double max_edge) {
  return uniform_mesh(scene, max_edge, nullptr);
}

}  // namespace penumbra::mesh
